#include "flexvi/ops/check_stereo.h"

#include "flexvi/core/error.h"
#include "flexvi/io/stereo_yaml.h"
#include "flexvi/pipeline/image_sets.h"

namespace flexvi::ops {

CheckStereoInputs ReadInputs(const CheckStereoRequest& request) {
  request.Check();
  CheckStereoInputs in;
  in.rig = ReadStereoRig(request.stereo, &in.rig_unit);
  in.pattern = Pattern::Parse(request.pattern);
  std::vector<std::string>
      unmatched;  // a check needs no full set: images without a partner are left out
  in.pairs = request.images.Pairs(&unmatched);
  return in;
}

CheckStereoResult Run(const CheckStereoRequest& request, const CheckStereoInputs& in,
                      const ProgressFn& progress) {
  request.Check();
  // A rig given in memory (Python's StereoRig) carries no unit.
  Require(
      in.rig_unit.empty() || in.pattern.unit == in.rig_unit,
      "the stereo file is in " + in.rig_unit + " but the pattern in " + in.pattern.unit);
  const StereoDetections d = DetectStereoPairs(
      in.pairs, in.pattern, request.detection.ToDetectorOptions(), progress);
  Require(!d.pairs.empty(), "the target was found in no image pair");
  CheckStereoResult r;
  r.check = CheckNeighbourDistances(in.rig, in.pattern, d.pairs, request.max_pair_rms);
  Require(r.check.pairs_checked > 0,
          "no pair is consistent with the rig (all " +
              std::to_string(r.check.pairs_skipped.size()) +
              " skipped): check the stereo file and the pairing");
  r.nominal = in.pattern.spacing;
  r.unit = in.pattern.unit;
  return r;
}

CheckStereoResult Run(const CheckStereoRequest& request, const ProgressFn& progress) {
  return Run(request, ReadInputs(request), progress);
}

}  // namespace flexvi::ops
