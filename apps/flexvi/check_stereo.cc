// flexvi check stereo: the rig's accuracy from the target's own geometry: every
// triangulated neighbour distance against the nominal spacing, by the one definition the
// metric depth step uses too (NeighbourDistanceErrors, docs/conventions.md).
#include "flexvi/ops/check_stereo.h"

#include <algorithm>
#include <iostream>
#include <memory>

#include "common.h"
#include "flexvi/core/finite_check.h"
#include "flexvi/ops/check_stereo_json.h"
#include "option_binding.h"

namespace flexvi::app {

namespace {

struct CheckStereoArgs {
  ops::CheckStereoRequest request;
  bool json = false;
};

void Run(const CheckStereoArgs& a) {
  const ops::CheckStereoResult r = ops::Run(a.request, DetectionProgress);
  const DistanceCheck& c = r.check;
  for (const auto& s : c.pairs_skipped) Info("skipped " + s);
  if (a.json) {
    std::cout << FiniteJsonText(ops::ToJson(r)) << "\n";
    return;
  }
  const std::string& unit = r.unit;
  std::printf(
      "%d pairs, %d neighbour distances (along the board's axes) against %.4g %s: mean "
      "error %+.4f, std "
      "%.4f, MAE %.4f, max %.4f %s\n",
      c.pairs_checked, c.distances, r.nominal, unit.c_str(), c.mean_error, c.std_error,
      c.mean_abs_error, c.max_abs_error, unit.c_str());
  // The pair farthest off on average, and whether its two views explain it.
  const auto worst =
      std::max_element(c.pairs.begin(), c.pairs.end(), [](const auto& x, const auto& y) {
        return std::abs(x.mean_error) < std::abs(y.mean_error);
      });
  std::printf(
      "largest pair bias %+.4f %s (%s): its cameras disagree by %+.4f %s along the "
      "baseline, which "
      "predicts %+.4f\n",
      worst->mean_error, unit.c_str(), worst->left_file.c_str(),
      worst->cameras_disagree_along_baseline, unit.c_str(), worst->predicted_bias);
}

}  // namespace

void AddCheckStereo(CLI::App* check) {
  auto args = std::make_shared<CheckStereoArgs>();
  auto* cmd = check->add_subcommand(
      "stereo", "triangulated target neighbour distances against the spacing");
  BindOptions(cmd, &args->request);
  cmd->add_flag("--json", args->json, "one JSON object on stdout");
  cmd->callback([args]() { Run(*args); });
}

}  // namespace flexvi::app
