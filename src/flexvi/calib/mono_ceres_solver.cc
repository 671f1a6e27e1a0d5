// The camera problem on Ceres (DENSE_SCHUR Levenberg-Marquardt): the reference the own
// solvers are tested against (MonoSolverKind::kCeres, ResampleSolverKind::kCeres).
#include "flexvi/calib/mono_solvers.h"
#include "flexvi/calib/reprojection_cost.h"
#include "flexvi/core/error.h"
#include "flexvi/core/parallel.h"

namespace flexvi::mono_solvers {
namespace {

// Stops a solve at its next iteration when `interrupted` says so.
class InterruptCallback : public ceres::IterationCallback {
 public:
  explicit InterruptCallback(const std::function<bool()>& interrupted) : interrupted_(interrupted) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return interrupted_ && interrupted_() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<bool()>& interrupted_;
};

}  // namespace

SolveOutcome SolveWithCeres(const std::vector<ViewObservations>& views, const MonoCalibrationOptions& o,
                   const BoardExtent& extent, SolverState* s, const std::vector<int>& weights) {
  ceres::Problem::Options po;
  ceres::Problem problem(po);
  const double aspect = o.fix_aspect_ratio ? o.aspect_ratio : 0.0;
  problem.AddParameterBlock(s->intrinsics.data(), kNumIntrinsics);
  const std::vector<int> constant = ConstantIntrinsicIndices(o);
  if (!constant.empty())
    problem.SetManifold(s->intrinsics.data(), new ceres::SubsetManifold(kNumIntrinsics, constant));
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (size_t v = 0; v < views.size(); ++v) {
    const int w = weights.empty() ? 1 : weights[v];
    if (w == 0) continue;
    auto cost = MakeViewCost(views[v], s->active[v], o.estimate_board_warp, extent, aspect);
    std::vector<double*> blocks = {s->intrinsics.data(), s->poses[v].data()};
    if (o.estimate_board_warp) blocks.push_back(s->warp.data());
    ceres::LossFunction* loss = w == 1 ? nullptr : new ceres::ScaledLoss(nullptr, w, ceres::TAKE_OWNERSHIP);
    problem.AddResidualBlock(cost.release(), loss, blocks);
    ordering->AddElementToGroup(s->poses[v].data(), 0);
  }
  ordering->AddElementToGroup(s->intrinsics.data(), 1);
  if (o.estimate_board_warp) ordering->AddElementToGroup(s->warp.data(), 1);

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.linear_solver_ordering.reset(ordering);
  so.num_threads = o.threads > 0 ? o.threads : DefaultThreadCount();
  so.max_num_iterations = o.max_iterations;
  so.initial_trust_region_radius = o.initial_trust_region_radius;
  so.function_tolerance = o.function_tolerance;
  so.gradient_tolerance = o.gradient_tolerance;
  so.parameter_tolerance = o.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  InterruptCallback interrupt(o.interrupted);
  if (o.interrupted) so.callbacks.push_back(&interrupt);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (o.interrupted && o.interrupted()) throw Error("interrupted");
  Require(summary.IsSolutionUsable(),
          "the calibration solver failed (" + summary.message +
              "): check the pattern size and that the images show the target");
  return {static_cast<int>(summary.iterations.size()), summary.termination_type == ceres::CONVERGENCE, false,
          summary.message};
}

}  // namespace flexvi::mono_solvers
