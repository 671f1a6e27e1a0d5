#pragma once
// The stages of CalibrateStereo before and around its joint solve, each a function that a
// test can call alone. SolveStereo (stereo_calibration.cc) runs them in this order, then the
// joint solve, the re-gate, the corner rejection and the metric depth step.
#include <utility>
#include <vector>

#include "flexvi/calib/stereo_calibration.h"

namespace flexvi::stereo_stages {

// Each pair's target pose in each camera alone (SolveTargetPose) and the rig it implies,
// T_right_left = T_right_target * T_left_target^-1.
struct PairRigs {
  std::vector<Rigid3> T_left_target, T_right_target, T_right_left;
};
PairRigs RigsFromEachCamera(const std::vector<StereoPairObservations>& pairs, const Camera& left,
                            const Camera& right);

// The median over the pairs of each pair's RMS (pixels, both views) with each view under its
// own board pose (`rigs`' T_left_target, T_right_target): the corners' noise as the cameras
// see it, whatever happened between a pair's two exposures.
double MedianOwnViewRms(const std::vector<StereoPairObservations>& pairs, const Camera& left, const Camera& right,
                        const PairRigs& rigs);

// The rig whose median distance to all the others is smallest (translation distance plus
// the mean baseline times the rotation angle): a medoid, which a minority of wrong pairs
// cannot move. Throws flexvi::Error for an empty list.
Rigid3 MedoidRig(const std::vector<Rigid3>& T_right_left);

// Symmetric boards (a chessboard with an odd number of corners both ways) may be numbered
// from opposite ends by the two cameras' detections. Reverses the right points of each pair
// whose reversed numbering fits `T_right_left` better (RightNumberingReversed), and solves
// its right pose and rig again. Returns the indices of the pairs renumbered.
std::vector<int> RenumberReversedRightViews(const Camera& left, const Camera& right, const Rigid3& T_right_left,
                                            std::vector<StereoPairObservations>* pairs, PairRigs* rigs);

// The simultaneity gate: pair v is kept when one board pose explains both its views,
// rigid_rms_px[v] <= max(min_gate_px, min(gate_factor * the median, max_gate_view_factor *
// view_noise_px)); view_noise_px is the pairs' median RMS of each view under its own board
// pose (0: no cap). The cap holds the gate when most pairs are not simultaneous, where
// their median says nothing of a consistent pair's. Sets each report's `used` and `reason`
// (which quotes its epipolar_rms_px); with reject_inconsistent_pairs off every pair is
// kept. Returns the kept pairs' indices.
std::vector<int> GateSimultaneousPairs(const std::vector<double>& rigid_rms_px, double view_noise_px,
                                       const StereoCalibrationOptions& o,
                                       std::vector<StereoPairReport>* reports);

// The board's neighbouring points in every pair, by id where views are partial: the pairs of
// points `spacing` apart, `spacing` the smallest distance between two points of any pair.
struct PairNeighbours {
  double spacing = 0;  // target unit
  std::vector<std::vector<std::pair<int, int>>> per_pair;
};
PairNeighbours NeighboursOfEachPair(const std::vector<StereoPairObservations>& pairs);

}  // namespace flexvi::stereo_stages
