// One assembly of the result's standard deviations for the camera and stereo solvers
// (std_dev_assembly.h): statuses, values, method names and warnings.
#include "flexvi/calib/std_dev_assembly.h"

#include <cstdio>

namespace flexvi {
namespace {

// fx = aspect_ratio fy where the options tie them (and the camera is not held whole).
void TieFxToFy(const MonoCalibrationOptions& o, bool held_whole, IntrinsicsStdDev* sd) {
  if (held_whole || !o.fix_aspect_ratio || o.fix_focal_length) return;
  sd->value[0] = o.aspect_ratio * sd->value[1];
  sd->status[0] = sd->status[1];
}

std::string Joined(const std::vector<std::string>& items, const char* separator) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

}  // namespace

IntrinsicsStdDev HeldIntrinsicsStdDev(const MonoCalibrationOptions& o, bool held_whole) {
  IntrinsicsStdDev sd;
  sd.status.fill(held_whole ? StdDevStatus::kFixed : StdDevStatus::kNotComputed);
  if (!held_whole)
    for (int i : ConstantIntrinsicIndices(o)) sd.status[i] = StdDevStatus::kFixed;
  TieFxToFy(o, held_whole, &sd);
  return sd;
}

IntrinsicsStdDev CovarianceIntrinsicsStdDev(const InformationStdDev& shared, int first,
                                            const MonoCalibrationOptions& o,
                                            bool held_whole) {
  IntrinsicsStdDev sd = HeldIntrinsicsStdDev(o, held_whole);
  if (!held_whole) {
    const std::vector<int> free_idx = FreeIntrinsicIndices(o);
    for (size_t c = 0; c < free_idx.size(); ++c) {
      sd.value[free_idx[c]] = shared.std_dev[first + c];
      sd.status[free_idx[c]] = shared.status[first + c];
    }
  }
  TieFxToFy(o, held_whole, &sd);
  return sd;
}

IntrinsicsStdDev BootstrapIntrinsicsStdDev(const std::vector<double>& figures_sd,
                                           int first, const IntrinsicsStdDev& covariance,
                                           const MonoCalibrationOptions& o,
                                           bool held_whole) {
  IntrinsicsStdDev sd = HeldIntrinsicsStdDev(o, held_whole);
  if (!held_whole)
    for (int i : FreeIntrinsicIndices(o)) {
      if (covariance.status[i] == StdDevStatus::kUndetermined) {
        sd.status[i] = StdDevStatus::kUndetermined;
        continue;
      }
      sd.value[i] = figures_sd[first + i];
      sd.status[i] = StdDevStatus::kEstimated;
    }
  TieFxToFy(o, held_whole, &sd);
  return sd;
}

void AddInformationWarnings(const InformationStdDev& shared,
                            const std::string& observations, bool stereo_wording,
                            std::vector<std::string>* warnings) {
  if (!shared.undetermined.empty())
    warnings->push_back(
        "the " + observations + " do not determine " + Joined(shared.undetermined, ", ") +
        ": the model is over-parameterised for these images" +
        (stereo_wording ? ""
                        : " (hold them fixed, e.g. k3 = 0, or take " + observations +
                              " that tilt the target and fill the image)"));
  if (!shared.over_parameterised.empty())
    warnings->push_back(
        "the model is over-parameterised: the " + observations +
        " determine only combinations of " + Joined(shared.over_parameterised, "; ") +
        "; their values and std devs " +
        (stereo_wording
             ? "mean little alone"
             : "are large and mean little alone (use the default model, or hold "
               "some fixed)"));
}

std::string BootstrapStdDevMethod(const std::string& observations, size_t solved, int n,
                                  uint64_t seed, const std::string& note) {
  char counts[160];
  std::snprintf(counts, sizeof(counts), "%zu resamples of %d ", solved, n);
  return "bootstrap over " + observations + " (" + counts + observations + ", seed " +
         std::to_string(seed) + note + ")";
}

bool AddBootstrapRunWarnings(const BootstrapRun& run, bool stereo_wording,
                             std::vector<std::string>* warnings) {
  if (run.failed > 0)
    warnings->push_back(std::to_string(run.failed) + " of " + std::to_string(run.drawn) +
                        " bootstrap resamples failed to solve and were left out");
  if (run.not_converged > 0)
    warnings->push_back(std::to_string(run.not_converged) +
                        " bootstrap resamples stopped before converging" +
                        (stereo_wording ? "" : " (max_iterations)"));
  if (run.figures.size() >= 10) return true;
  warnings->push_back("too few bootstrap resamples solved: no std dev is given");
  return false;
}

void StdDevComparison::AddIntrinsics(const std::string& prefix,
                                     const IntrinsicsStdDev& method,
                                     const IntrinsicsStdDev& covariance) {
  for (int i = 0; i < kNumIntrinsics; ++i)
    Add(prefix + IntrinsicNames()[i], method.value[i], covariance.value[i],
        method.status[i] == StdDevStatus::kEstimated &&
            covariance.status[i] == StdDevStatus::kEstimated);
}

void StdDevComparison::Add(const std::string& name, double method_sd,
                           double covariance_sd, bool both_estimated) {
  names_.push_back(name);
  method_sd_.push_back(method_sd);
  covariance_sd_.push_back(covariance_sd);
  compare_.push_back(both_estimated);
}

std::string StdDevComparison::Warning(double factor) const {
  return DisagreementWarning(names_, method_sd_, covariance_sd_, compare_, factor);
}

}  // namespace flexvi
