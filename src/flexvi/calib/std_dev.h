// Standard deviations of calibrated parameters, shared by the camera and stereo solvers
// (docs/uncertainty.md): how they are computed (StdDevMethod, StdDevOptions), whether a
// parameter has one (StdDevStatus), how one camera's are stored (IntrinsicsStdDev), the
// covariance's from an information matrix, the bootstrap's settings, and the comparison
// of the two methods. Kept apart from the solvers so that stereo (and a rig) speak the
// same words as the camera without depending on its solver.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "flexvi/camera/camera.h"
#include "flexvi/core/bootstrap.h"

namespace flexvi {

// How the standard deviations a result stands behind (`std_dev`) are computed
// (docs/uncertainty.md).
enum class StdDevMethod {
  // Whole views resampled with replacement and re-solved (seeded, deterministic): captures
  // the errors that are common to a view (board pose, lighting, bow, timing), which on
  // real images dominate. The default.
  kBootstrap,
  // sigma^2 (J^T J)^-1 alone: assumes independent corner noise, and on real images is 2-5x
  // too small.
  kCovariance,
};
const char* StdDevMethodName(StdDevMethod method);

// Whether a parameter has a standard deviation, or why not.
enum class StdDevStatus {
  kNotComputed,   // not asked for, or the method failed (see the result's warnings)
  kEstimated,     // the value is the standard deviation
  kFixed,         // held fixed by the options: no uncertainty is claimed
  kUndetermined,  // the data do not determine it (singular information)
};
const char* StdDevStatusName(StdDevStatus status);

// How a camera's bootstrap resamples are solved (both from the full data's optimum, to the
// resample tolerance, on the same objective).
enum class ResampleSolverKind {
  // Chord (simplified Gauss-Newton) steps on the reduced normal equations the covariance
  // uses (the poses eliminated view by view): the optimum's normal equations for every
  // step, the exact gradient at each, so the same optimum (std devs equal to 1.5e-6 of
  // Gauss-Newton's solved to 1e-13 on the real views); Levenberg-Marquardt takes over if a
  // step fails. A step costs one Jacobian: 3x fewer instructions than Gauss-Newton's, about
  // 10x fewer than Ceres'. The default.
  kGaussNewton,
  // Ceres, as the main solve (resample_trust_region_radius applies): the reference.
  kCeres,
};

// Settings of the standard deviations, shared by the camera and stereo solvers.
struct StdDevOptions {
  bool compute = true;
  StdDevMethod method = StdDevMethod::kBootstrap;
  int bootstrap_samples = 100;        // resamples; the std dev itself is good to ~7% at 100
  uint64_t seed = 1;                  // resampling seed: same seed, same figures
  int threads = 0;                    // resamples solved in parallel; 0: all cores
  double disagreement_factor = 2.0;   // warn when bootstrap and covariance differ by more
  // Resamples start at the optimum and stop at this relative cost change: their scatter,
  // not their last digits, is the figure. 1e-8 (1e-9 before 2026-12-15, 12% more work in
  // calibrate camera): std devs within 1e-3 (relative) of resamples solved to 1e-14
  // (MonoCalibrationTest.BootstrapResamplesReachTheirOptimum, 30 synthetic views; 2.3e-4
  // on the 95 real views), against the bootstrap's own ~7% at 100 resamples.
  double resample_function_tolerance = 1e-8;
  // A camera resample's initial trust region radius when Ceres solves it (kCeres below), or
  // Levenberg-Marquardt finishes it (a chord step failed: kGaussNewton). It
  // starts at the full data's optimum, so a wide region (as the stereo solves have it) takes
  // near Gauss-Newton steps from the first iteration: 4 to 6 iterations a resample on the
  // real views, where Ceres' default 1e4 (the setting before 2026-12-15) took 9 to 11 to
  // the same tolerance and figures (MonoCalibrationTest.BootstrapResamplesReachTheirOptimum).
  double resample_trust_region_radius = 1e8;
  // How a camera's resamples are solved (the stereo resamples are Ceres').
  ResampleSolverKind resample_solver = ResampleSolverKind::kGaussNewton;
  // A parameter is reported as over-parameterised when its variance is this many times what
  // it would be were the other parameters known (variance inflation factor): the data
  // determine only a combination of it with others.
  double max_variance_inflation = 1e5;
  // Called as bootstrap resamples complete: (done, total), from worker threads; may be
  // empty. An exception it throws stops the calibration and reaches the caller.
  ProgressFn progress;
  void Check() const;
};

// Standard deviations of one camera's intrinsics (camera.h layout); a value means something
// only where its status is kEstimated.
struct IntrinsicsStdDev {
  std::array<double, kNumIntrinsics> value{};
  std::array<StdDevStatus, kNumIntrinsics> status{};
};

// Standard deviations from the information matrix `information` (J^T J of the shared
// parameters, the per-view poses eliminated) times the residual variance `sigma2`, with
// the parameters the data do not determine: a (numerically) singular direction makes its
// parameters kUndetermined; a variance inflation above `max_variance_inflation` names the
// parameter in `over_parameterised` (its std dev stays, large).
struct InformationStdDev {
  std::vector<double> std_dev;
  std::vector<StdDevStatus> status;
  Eigen::MatrixXd covariance;                  // zero when singular
  std::vector<std::string> undetermined;       // names
  std::vector<std::string> over_parameterised; // names, with the partner they trade off with
};
InformationStdDev StdDevFromInformation(const Eigen::MatrixXd& information, double sigma2,
                                        const std::vector<std::string>& names,
                                        double max_variance_inflation);

// The bootstrap driver's settings (core/bootstrap.h) of these std dev options: at least
// min(n, 3) distinct views or pairs a resample.
BootstrapSettings BootstrapSettingsOf(const StdDevOptions& options, int n);
// The warning when the two methods disagree by more than `factor` on any estimated
// parameter (empty when they agree).
std::string DisagreementWarning(const std::vector<std::string>& names, const std::vector<double>& method_sd,
                                const std::vector<double>& covariance_sd, const std::vector<bool>& compare,
                                double factor);

}  // namespace flexvi
