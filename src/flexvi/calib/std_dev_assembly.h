#pragma once
// How a solver's figures become a result's standard deviations, one way for the camera
// and the stereo solver (and a rig's to come): each camera's IntrinsicsStdDev from the
// covariance of the shared parameters or from the bootstrap's figures, with the same
// statuses (fixed where the options hold a parameter, fx following fy where they tie it,
// undetermined where the covariance is singular), the same method names and the same
// warnings. Before, the two solvers wrote this twice and had drifted (the stereo
// bootstrap called a tied fx "fixed"). Internal.
#include <cstdint>
#include <string>
#include <vector>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/core/bootstrap.h"

namespace flexvi {

// std_dev_method of the covariance method.
inline constexpr const char* kCovarianceStdDevMethod =
    "covariance (independent corner noise)";

// One camera's standard deviations before a method ran: kFixed where `o` holds a
// parameter (every one with `held_whole`: stereo's fix_intrinsics), kNotComputed
// elsewhere, fx's following fy's where fx is tied to fy.
IntrinsicsStdDev HeldIntrinsicsStdDev(const MonoCalibrationOptions& o, bool held_whole);

// One camera's covariance standard deviations from those of the shared parameters
// (StdDevFromInformation): the free intrinsic FreeIntrinsicIndices(o)[c] is at index
// `first + c` of `shared` (none with `held_whole`).
IntrinsicsStdDev CovarianceIntrinsicsStdDev(const InformationStdDev& shared, int first,
                                            const MonoCalibrationOptions& o,
                                            bool held_whole);

// One camera's bootstrap standard deviations: intrinsic i's is `figures_sd[first + i]`,
// the resamples' std dev of its figure. Fixed where held; undetermined where `covariance`
// says so (the bootstrap scatters a parameter the data do not determine as it likes);
// else estimated.
IntrinsicsStdDev BootstrapIntrinsicsStdDev(const std::vector<double>& figures_sd,
                                           int first, const IntrinsicsStdDev& covariance,
                                           const MonoCalibrationOptions& o,
                                           bool held_whole);

// The warnings of the shared parameters' covariance: the parameters the data do not
// determine, and those it determines only in combination with others
// (over-parameterised). `observations` names what the data are made of: "views", "pairs".
// `stereo_wording`: the stereo solver's shorter texts, without the advice (kept so that
// its results read as before).
void AddInformationWarnings(const InformationStdDev& shared,
                            const std::string& observations, bool stereo_wording,
                            std::vector<std::string>* warnings);

// std_dev_method of a bootstrap over `n` observations ("views", "pairs") of which
// `solved` resamples solved: "bootstrap over views (98 resamples of 12 views, seed 1)",
// `note` after the seed.
std::string BootstrapStdDevMethod(const std::string& observations, size_t solved, int n,
                                  uint64_t seed, const std::string& note = "");

// The warnings of a bootstrap run: resamples that failed to solve, resamples that stopped
// before converging. Returns false, warning that no std dev is given, when fewer than 10
// resamples solved. `stereo_wording` as for AddInformationWarnings.
bool AddBootstrapRunWarnings(const BootstrapRun& run, bool stereo_wording,
                             std::vector<std::string>* warnings);

// The figures whose two standard deviations (the method's, the covariance's) are compared
// by DisagreementWarning: those both methods estimate.
class StdDevComparison {
 public:
  // A camera's intrinsics, named "<prefix><name>" (IntrinsicNames()).
  void AddIntrinsics(const std::string& prefix, const IntrinsicsStdDev& method,
                     const IntrinsicsStdDev& covariance);
  void Add(const std::string& name, double method_sd, double covariance_sd,
           bool both_estimated);
  // DisagreementWarning over the figures added, in their order (empty when they agree).
  std::string Warning(double factor) const;

 private:
  std::vector<std::string> names_;
  std::vector<double> method_sd_, covariance_sd_;
  std::vector<bool> compare_;
};

}  // namespace flexvi
