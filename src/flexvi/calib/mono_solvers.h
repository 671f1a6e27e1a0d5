#pragma once
// The camera problem's solvers and what they share. CalibrateCamera's solves and the
// bootstrap resamples minimise the same objective (squared pixel errors of every view's
// points still used) on the same sparse structure: each view's pose touches only itself
// and the shared parameters (free intrinsics, then the bow), so the poses are eliminated
// view by view. Three solvers, each in its own file:
//   SolveOnNormalEquations (mono_normal_equations.cc): Levenberg-Marquardt on the reduced
//     normal equations, the default;
//   SolveByChord (mono_chord_solver.cc): chord steps on the optimum's normal equations, the
//     default for bootstrap resamples;
//   SolveWithCeres (mono_ceres_solver.cc): Ceres' DENSE_SCHUR, the reference.
// The linearisation they share is in mono_linearisation.cc. Internal: carries Ceres types.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include <ceres/ceres.h>
#include <Eigen/Core>

#include "flexvi/calib/board_extent.h"
#include "flexvi/calib/mono_calibration.h"
#include "flexvi/calib/mono_stages.h"

namespace flexvi::mono_solvers {

using mono_stages::SolverState;

struct SolveOutcome {
  int iterations = 0;
  bool converged = true;
  bool handed_over = false;  // SolveByChord: Levenberg-Marquardt finished the solve
  std::string message;
};

// Marks `out` converged, its message "converged: <rule> <value> < <tolerance>".
void MarkConverged(const char* rule, double value, double tolerance, SolveOutcome* out);

// --- The linearisation (mono_linearisation.cc) ---

// The shared parameters' layout: free intrinsic indices (camera.h), and whether the bow is
// estimated.
struct SharedColumns {
  std::vector<int> free_idx;
  int nw = 0;
  int size() const { return static_cast<int>(free_idx.size()) + nw; }
};
SharedColumns SharedColumnsOf(const MonoCalibrationOptions& o);

// One view's cost over its points still used (`active`), the bow with `warp`, fx tied to
// `aspect` fy when `aspect` > 0.
std::unique_ptr<ceres::CostFunction> MakeViewCost(const ViewObservations& v, const std::vector<char>& active,
                                                  bool warp, const BoardExtent& extent, double aspect);

// The views' costs over their points still used (built once: Evaluate is const, so the
// resamples share them across threads).
using ViewCostList = std::vector<std::unique_ptr<ceres::CostFunction>>;
ViewCostList ViewCosts(const std::vector<ViewObservations>& views, const SolverState& s,
                       const MonoCalibrationOptions& o, const BoardExtent& extent);

// Residual vectors (pixels) per view, per point, for every point (active or not).
std::vector<std::vector<Eigen::Vector2d>> AllResiduals(const std::vector<ViewObservations>& views,
                                                       const SolverState& s, const MonoCalibrationOptions& o,
                                                       const BoardExtent& extent);

// One view linearised at a state: its residuals' Jacobian split into the shared parameters
// (free intrinsics, then the bow) and its pose, as the blocks of the normal equations,
// U = Jp^T Jp, W = Js^T Jp, V = Js^T Js, gp = Jp^T r, gs = Js^T r. The covariance takes
// the Schur complement V - W U^-1 W^T at the optimum; a resample's chord steps
// (SolveByChord) the weighted sum of the same over its views.
struct ViewLinearisation {
  Eigen::Matrix<double, 6, 6> U;
  Eigen::MatrixXd W, V;
  Eigen::Matrix<double, 6, 1> gp;
  Eigen::VectorXd gs;
  double sum_sq = 0;
};
ViewLinearisation Linearise(const ceres::CostFunction& cost, const SolverState& s, size_t v,
                            const SharedColumns& cols);

// Squared error of one view's residuals at a state (pixels^2).
double ViewSumSq(const ceres::CostFunction& cost, const SolverState& s, size_t v);

// Only the gradient and the squared error of a view at a state (SolveByChord).
struct ViewGradient {
  Eigen::VectorXd gs;
  Eigen::Matrix<double, 6, 1> gp;
  double sum_sq = 0;
};
void UpdateGradient(const ceres::CostFunction& cost, const SolverState& s, size_t v, const SharedColumns& cols,
                    ViewGradient* l);

// One view's part of the linear model's decrease for a step (ds shared, dp its pose):
// -(2 step' g + step' H step), H = J' J from `blocks` (undamped), g = (gs, gp).
double PredictedDecrease(const ViewLinearisation& blocks, const Eigen::VectorXd& gs,
                         const Eigen::Matrix<double, 6, 1>& gp, const Eigen::VectorXd& ds,
                         const Eigen::Matrix<double, 6, 1>& dp);

// The parameters of a state, not its corner flags (a trial step's state, without
// reallocating them).
void CopyParameters(const SolverState& from, SolverState* to);

// --- The solvers ---

// Levenberg-Marquardt on the reduced normal equations of ViewLinearisation: the poses are
// eliminated view by view, as Ceres' Schur solver does, so a step costs one small dense
// solve on the shared parameters. Views are weighted by `weights` (empty: all 1; 0 leaves a
// view out: the bootstrap's counts). `at_start` (may be null): each view already
// linearised at *s. The damping is Ceres': lambda times the normal equations' diagonal,
// starting at 1 / initial_trust_region_radius and updated by the gain ratio (Nielsen).
// Stops, converged, when a step changes the cost by less than `function_tolerance`
// (relative, as Ceres' function tolerance), or when the linear model predicts less than
// that (at the optimum already). About 4x fewer instructions an iteration than Ceres on
// these small problems; the same optimum (MonoCalibrationTest.OwnSolverReachesCeresOptimum).
SolveOutcome SolveOnNormalEquations(const ViewCostList& costs, const SharedColumns& cols,
                                    const std::vector<ViewLinearisation>* at_start,
                                    const std::vector<int>& weights, const MonoCalibrationOptions& o,
                                    SolverState* s);

// Each view's pose eliminated from its blocks at the optimum, once for all resamples:
// U^-1, W U^-1 and the view's Schur term V - W U^-1 W^T.
struct ChordBlocks {
  Eigen::Matrix<double, 6, 6> u_inv;
  Eigen::MatrixXd wu_inv, schur;
};
std::vector<ChordBlocks> ChordBlocksOf(const std::vector<ViewLinearisation>& at_optimum);

// A bootstrap resample solved by chord (simplified Gauss-Newton) steps from the optimum:
// every step takes the normal equations of the optimum, `at_optimum` (weighted by the
// resample's `weights`), and the exact gradient at the current state. The same optimum
// as Gauss-Newton's (where the gradient is zero), at about its rate from within a few std
// devs of the optimum, where J^T J barely changes; a step then costs a Jacobian and a
// gradient, not the normal equations (three Jacobians' instructions), and the reduced
// system is factored once. The same stopping rules as SolveOnNormalEquations; a step that
// does not lower the cost hands over to it, from where the chord stopped.
SolveOutcome SolveByChord(const ViewCostList& costs, const SharedColumns& cols,
                          const std::vector<ViewLinearisation>& at_optimum, const std::vector<ChordBlocks>& blocks,
                          const std::vector<int>& weights, const MonoCalibrationOptions& o, SolverState* s);

// Ceres' solve. `weights` (empty: all 1) multiply each view's squared errors; 0 leaves a
// view out (the bootstrap's counts).
SolveOutcome SolveWithCeres(const std::vector<ViewObservations>& views, const MonoCalibrationOptions& o,
                            const BoardExtent& extent, SolverState* s, const std::vector<int>& weights = {});

}  // namespace flexvi::mono_solvers
