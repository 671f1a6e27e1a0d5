// Standard deviations shared by the camera and stereo solvers (std_dev.h): the names of
// methods and statuses, the options' checks, the covariance from an information matrix,
// the bootstrap's settings and the comparison of the two methods.
#include "flexvi/calib/std_dev.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "flexvi/core/error.h"

namespace flexvi {

const char* StdDevMethodName(StdDevMethod m) {
  return m == StdDevMethod::kBootstrap ? "bootstrap" : "covariance";
}

const char* StdDevStatusName(StdDevStatus s) {
  switch (s) {
    case StdDevStatus::kEstimated: return "estimated";
    case StdDevStatus::kFixed: return "fixed";
    case StdDevStatus::kUndetermined: return "not determined by the data";
    case StdDevStatus::kNotComputed: break;
  }
  return "not computed";
}

void StdDevOptions::Check() const {
  Require(method == StdDevMethod::kCovariance || bootstrap_samples >= 10,
          "the bootstrap needs at least 10 resamples");
  Require(disagreement_factor > 1 && max_variance_inflation > 1,
          "std dev disagreement factor and variance inflation limit must be above 1");
  Require(threads >= 0, "std dev threads must not be negative");
  Require(resample_function_tolerance > 0 && resample_function_tolerance < 1e-3,
          "resample tolerance must be in (0, 1e-3)");
  Require(resample_trust_region_radius > 0 && resample_trust_region_radius <= 1e16,
          "resample trust region radius must be in (0, 1e16]");
}

InformationStdDev StdDevFromInformation(const Eigen::MatrixXd& info, double sigma2,
                                        const std::vector<std::string>& names, double max_inflation) {
  const int n = static_cast<int>(info.rows());
  InformationStdDev out;
  out.std_dev.assign(n, 0.0);
  out.status.assign(n, StdDevStatus::kEstimated);
  out.covariance = Eigen::MatrixXd::Zero(n, n);
  if (n == 0) return out;
  // Scaled to unit diagonal, so that units (pixels against unitless k) do not decide.
  Eigen::VectorXd scale(n);
  for (int i = 0; i < n; ++i) scale(i) = info(i, i) > 0 ? 1.0 / std::sqrt(info(i, i)) : 0.0;
  const Eigen::MatrixXd c = scale.asDiagonal() * info * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c);
  const Eigen::VectorXd& lambda = eig.eigenvalues();  // ascending
  // A direction whose information is below 1e-12 of the unit diagonal is not determined
  // (double rounding of J^T J reaches about 1e-14).
  std::vector<bool> undetermined(n, false);
  for (int i = 0; i < n; ++i) undetermined[i] = info(i, i) <= 0;
  for (int k = 0; k < n; ++k) {
    if (lambda(k) > 1e-12) break;
    for (int i = 0; i < n; ++i)
      if (std::abs(eig.eigenvectors()(i, k)) > 0.2) undetermined[i] = true;
  }
  if (std::any_of(undetermined.begin(), undetermined.end(), [](bool u) { return u; })) {
    for (int i = 0; i < n; ++i) {
      out.status[i] = undetermined[i] ? StdDevStatus::kUndetermined : StdDevStatus::kNotComputed;
      if (undetermined[i]) out.undetermined.push_back(names[i]);
    }
    return out;
  }
  const Eigen::MatrixXd c_inv = eig.eigenvectors() * lambda.cwiseInverse().asDiagonal() *
                                eig.eigenvectors().transpose();
  out.covariance = sigma2 * scale.asDiagonal() * c_inv * scale.asDiagonal();
  for (int i = 0; i < n; ++i) {
    out.std_dev[i] = std::sqrt(std::max(0.0, out.covariance(i, i)));
    // c_inv(i, i) is the variance inflation: 1 / (1 - R^2) of i on the others.
    if (c_inv(i, i) > max_inflation) {
      int partner = -1;
      double best = 0;
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        const double rho = std::abs(c_inv(i, j)) / std::sqrt(c_inv(i, i) * c_inv(j, j));
        if (rho > best) { best = rho; partner = j; }
      }
      char buf[200];
      std::snprintf(buf, sizeof(buf), "%s (variance inflation %.2g; correlation %.5f with %s)", names[i].c_str(),
                    c_inv(i, i), best, partner >= 0 ? names[partner].c_str() : "-");
      out.over_parameterised.push_back(buf);
    }
  }
  return out;
}

std::string DisagreementWarning(const std::vector<std::string>& names, const std::vector<double>& method_sd,
                                const std::vector<double>& cov_sd, const std::vector<bool>& compare,
                                double factor) {
  std::string list;
  double lo = 1e300, hi = 0;
  for (size_t i = 0; i < names.size(); ++i) {
    if (!compare[i] || cov_sd[i] <= 0) continue;
    const double ratio = method_sd[i] / cov_sd[i];
    if (ratio <= factor && ratio >= 1 / factor) continue;
    list += (list.empty() ? "" : ", ") + names[i];
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
  }
  if (list.empty()) return "";
  char buf[160];
  std::snprintf(buf, sizeof(buf), " are %.2g to %.2gx the covariance's", lo, hi);
  return "the bootstrap std devs of " + list + buf +
         " (which assumes independent corner noise): the bootstrap's std_dev stands, "
         "std_dev_covariance is beside it";
}

BootstrapSettings BootstrapSettingsOf(const StdDevOptions& so, int n) {
  BootstrapSettings b;
  b.samples = so.bootstrap_samples;
  b.seed = so.seed;
  b.min_distinct = std::min(n, 3);
  b.threads = so.threads;
  b.progress = so.progress;
  return b;
}

}  // namespace flexvi
