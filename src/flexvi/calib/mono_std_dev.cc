// The camera's standard deviations (docs/uncertainty.md), the last stage of CalibrateCamera:
// the covariance's from the Schur complement of J^T J at the optimum, and the bootstrap's
// over views, each resample re-solved from the optimum (by chord steps, or Ceres) with the
// corners kept as they are. Both fill the result through the assembly the stereo solver
// shares (std_dev_assembly.h); what is the camera's alone is here: its information matrix,
// the intrinsics' covariance matrix the reports propagate, the bow's std devs and the
// resamples kept for the projection uncertainty.
#include <algorithm>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "flexvi/calib/mono_solvers.h"
#include "flexvi/calib/mono_stages.h"
#include "flexvi/calib/std_dev_assembly.h"

namespace flexvi::mono_stages {
namespace {

using mono_solvers::SharedColumns;
using mono_solvers::ViewLinearisation;

// Covariance standard deviations from the Schur complement of J^T J on the shared
// parameters (free intrinsics, then the bow). `at_optimum`: each view linearised at the
// optimum (mono_solvers::Linearise on `cols`).
void CovarianceStdDev(const std::vector<ViewLinearisation>& at_optimum, const SharedColumns& cols,
                      const MonoCalibrationOptions& o, double sum_sq, int num_residuals,
                      MonoCalibrationResult* result) {
  const std::vector<int>& free_idx = cols.free_idx;
  const int nf = static_cast<int>(free_idx.size());
  const int nw = cols.nw;
  const int ns = cols.size();
  Eigen::MatrixXd schur = Eigen::MatrixXd::Zero(ns, ns);
  for (const ViewLinearisation& l : at_optimum) schur += l.V - l.W * l.U.ldlt().solve(l.W.transpose());
  const int num_params = ns + 6 * static_cast<int>(at_optimum.size());
  const double sigma2 = sum_sq / std::max(1, num_residuals - num_params);
  std::vector<std::string> names;
  for (int i : free_idx) names.push_back(IntrinsicNames()[i]);
  if (nw) { names.push_back("board_warp_x"); names.push_back("board_warp_y"); }
  const InformationStdDev sd =
      StdDevFromInformation(schur, sigma2, names, o.std_dev_options.max_variance_inflation);
  result->SetStdDevCovariance(CovarianceIntrinsicsStdDev(sd, 0, o, false));
  for (int c = 0; c < nw; ++c) result->board_warp_std_covariance[c] = sd.std_dev[nf + c];
  if (sd.covariance.rows() == ns) {
    result->intrinsics_covariance = Eigen::MatrixXd::Zero(kNumIntrinsics, kNumIntrinsics);
    for (int a = 0; a < nf; ++a)
      for (int b = 0; b < nf; ++b) result->intrinsics_covariance(free_idx[a], free_idx[b]) = sd.covariance(a, b);
  }
  AddInformationWarnings(sd, "views", false, &result->warnings);
}

// The resamples' sample covariance of the intrinsics (zero where held).
Eigen::MatrixXd BootstrapIntrinsicsCovariance(const std::vector<std::vector<double>>& figures,
                                              const MonoCalibrationOptions& o) {
  Eigen::MatrixXd x(figures.size(), kNumIntrinsics);
  for (size_t b = 0; b < figures.size(); ++b)
    for (int i = 0; i < kNumIntrinsics; ++i) x(b, i) = figures[b][i];
  const Eigen::MatrixXd centred = x.rowwise() - x.colwise().mean();
  Eigen::MatrixXd covariance = centred.transpose() * centred / static_cast<double>(figures.size() - 1);
  for (int i : ConstantIntrinsicIndices(o)) {
    covariance.row(i).setZero();
    covariance.col(i).setZero();
  }
  return covariance;
}

}  // namespace

void StandardDeviations(const std::vector<ViewObservations>& views, const SolverState& s,
                        const MonoCalibrationOptions& o, const BoardExtent& extent, double sum_sq,
                        int num_residuals, MonoCalibrationResult* result) {
  const StdDevOptions& so = o.std_dev_options;
  result->SetStdDev(HeldIntrinsicsStdDev(o, false));
  // Every view linearised once at the optimum: the covariance and each resample's first
  // step use the same blocks.
  const auto costs = mono_solvers::ViewCosts(views, s, o, extent);
  const SharedColumns cols = mono_solvers::SharedColumnsOf(o);
  std::vector<ViewLinearisation> at_optimum(views.size());
  for (size_t v = 0; v < views.size(); ++v) at_optimum[v] = mono_solvers::Linearise(*costs[v], s, v, cols);
  CovarianceStdDev(at_optimum, cols, o, sum_sq, num_residuals, result);
  if (so.method == StdDevMethod::kCovariance) {
    result->SetStdDev(result->StdDevCovariance());
    result->board_warp_std = result->board_warp_std_covariance;
    result->std_dev_method = kCovarianceStdDevMethod;
    return;
  }
  const int n = static_cast<int>(views.size());
  const MonoCalibrationOptions resample = ResampleOptions(o);
  BootstrapSettings settings = BootstrapSettingsOf(so, n);
  settings.interrupted = o.interrupted;
  // Each resample re-solved from the optimum, its views weighted by how often they were
  // drawn; its figures: the intrinsics, then the bow. Each resample's camera and poses are
  // kept too (the projection uncertainty carries them).
  std::vector<BootstrapResample> kept(settings.samples);
  const std::vector<mono_solvers::ChordBlocks> chord = so.resample_solver == ResampleSolverKind::kCeres
                                                           ? std::vector<mono_solvers::ChordBlocks>()
                                                           : mono_solvers::ChordBlocksOf(at_optimum);
  const BootstrapRun run =
      RunBootstrap(n, settings, [&](size_t draw, const std::vector<int>& counts, std::vector<double>* f) {
        SolverState copy = s;
        const mono_solvers::SolveOutcome outcome =
            so.resample_solver == ResampleSolverKind::kCeres
                ? mono_solvers::SolveWithCeres(views, resample, extent, &copy, counts)
                : mono_solvers::SolveByChord(costs, cols, at_optimum, chord, counts, resample, &copy);
        f->assign(copy.intrinsics.begin(), copy.intrinsics.end());
        f->push_back(copy.warp[0]);
        f->push_back(copy.warp[1]);
        BootstrapResample& k = kept[draw];
        k.view_counts = counts;
        k.iterations = outcome.iterations;
        k.handed_over = outcome.handed_over;
        k.intrinsics = copy.intrinsics;
        if (o.fix_aspect_ratio) k.intrinsics[0] = o.aspect_ratio * copy.intrinsics[1];
        for (const auto& p : copy.poses)
          k.T_camera_target.push_back(
              Rigid3::FromAxisAngle(Eigen::Vector3d(p[0], p[1], p[2]), Eigen::Vector3d(p[3], p[4], p[5])));
        return outcome.converged;
      });
  for (size_t draw : run.solved_draws) result->bootstrap_resamples.push_back(std::move(kept[draw]));
  const std::vector<std::vector<double>>& good = run.figures;
  result->std_dev_method = BootstrapStdDevMethod("views", good.size(), n, so.seed);
  if (!AddBootstrapRunWarnings(run, false, &result->warnings)) {
    result->intrinsics_covariance.resize(0, 0);
    result->bootstrap_resamples.clear();
    return;
  }
  const std::vector<double> sd = ColumnStdDev(good);
  result->intrinsics_covariance = BootstrapIntrinsicsCovariance(good, o);
  result->SetStdDev(BootstrapIntrinsicsStdDev(sd, 0, result->StdDevCovariance(), o, false));
  result->board_warp_std = Eigen::Vector2d(sd[kNumIntrinsics], sd[kNumIntrinsics + 1]);
  StdDevComparison comparison;
  comparison.AddIntrinsics("", result->StdDev(), result->StdDevCovariance());
  const std::string w = comparison.Warning(so.disagreement_factor);
  if (!w.empty()) result->warnings.push_back(w);
}

}  // namespace flexvi::mono_stages
