// flexvi check stereo: the rig's accuracy from the target's own geometry: every
// triangulated neighbour distance against the nominal spacing, by the one definition the
// metric depth step uses too (NeighbourDistanceErrors, docs/conventions.md).
#include <algorithm>
#include <iostream>
#include <memory>

#include "common.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/core/error.h"
#include "flexvi/io/stereo_yaml.h"

namespace flexvi::app {

namespace {

struct CheckStereoArgs {
  std::string stereo;
  StereoImageArgs images;
  double max_pair_rms = 1.0;
  bool json = false;
};

void Run(const CheckStereoArgs& a) {
  std::string unit;
  const StereoRig rig = ReadStereoRig(a.stereo, &unit);
  const Pattern pattern = Pattern::Parse(a.images.detection.pattern);
  Require(pattern.unit == unit, "the stereo file is in " + unit + " but the pattern in " + pattern.unit);
  const DetectedPairs d = DetectStereoPairs(a.images, pattern);
  const DistanceCheck c = CheckNeighbourDistances(rig, pattern, d.pairs, a.max_pair_rms);
  for (const auto& s : c.pairs_skipped) Info("skipped " + s);
  Require(c.pairs_checked > 0, "no pair is consistent with the rig (all skipped): check the stereo file and the pairing");
  if (a.json) {
    nlohmann::json pairs = nlohmann::json::array();
    for (const auto& p : c.pairs)
      pairs.push_back({{"left", p.left_file}, {"right", p.right_file}, {"mean_error", p.mean_error},
                       {"mean_abs_error", p.mean_abs_error}, {"max_abs_error", p.max_abs_error},
                       {"rigid_rms_px", p.rigid_rms_px},
                       {"cameras_disagree_along_baseline", p.cameras_disagree_along_baseline},
                       {"predicted_bias", p.predicted_bias}});
    std::cout << FiniteJsonText(nlohmann::json({{"pairs_checked", c.pairs_checked},
                                 {"pairs", pairs},
                                 {"pairs_skipped", c.pairs_skipped},
                                 {"distances", c.distances},
                                 {"nominal", pattern.spacing},
                                 {"unit", pattern.unit},
                                 {"error_definition",
                                  "(p_b - p_a) . R n / |n| - |n|: triangulated neighbour vector along the board's "
                                  "direction n (rotation R of the pair's rigid board pose) minus the nominal length"},
                                 {"mean_error", c.mean_error},
                                 {"std_error", c.std_error},
                                 {"mean_abs_error", c.mean_abs_error},
                                 {"max_abs_error", c.max_abs_error}}))
              << "\n";
    return;
  }
  std::printf("%d pairs, %d neighbour distances (along the board's axes) against %.4g %s: mean error %+.4f, std "
              "%.4f, MAE %.4f, max %.4f %s\n",
              c.pairs_checked, c.distances, pattern.spacing, unit.c_str(), c.mean_error, c.std_error,
              c.mean_abs_error, c.max_abs_error, unit.c_str());
  // The pair farthest off on average, and whether its two views explain it.
  const auto worst = std::max_element(c.pairs.begin(), c.pairs.end(), [](const auto& x, const auto& y) {
    return std::abs(x.mean_error) < std::abs(y.mean_error);
  });
  std::printf("largest pair bias %+.4f %s (%s): its cameras disagree by %+.4f %s along the baseline, which "
              "predicts %+.4f\n",
              worst->mean_error, unit.c_str(), worst->left_file.c_str(), worst->cameras_disagree_along_baseline,
              unit.c_str(), worst->predicted_bias);
}

}  // namespace

void AddCheckStereo(CLI::App* check) {
  auto args = std::make_shared<CheckStereoArgs>();
  auto* cmd = check->add_subcommand("stereo", "triangulated target neighbour distances against the spacing");
  cmd->add_option("--stereo", args->stereo, "stereo YAML")->required();
  args->images.Add(cmd);
  cmd->add_option("--max-pair-rms", args->max_pair_rms, "skip pairs one board pose cannot fit this well (px)")->capture_default_str();
  cmd->add_flag("--json", args->json, "one JSON object on stdout");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
