#include "flexvi/calib/reprojection_cost.h"

#include <gtest/gtest.h>

#include <memory>
#include <random>

namespace flexvi {
namespace {

// The analytic Jacobians equal Ceres' automatic derivatives of the templated functor.
TEST(ReprojectionCostTest, AnalyticJacobiansEqualAutodiff) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  const BoardExtent extent{0, 160, 0, 120};
  for (int trial = 0; trial < 10; ++trial) {
    double intrinsics[kNumIntrinsics] = {2600 + 50 * u(rng), 2590, 680, 510, 0.1 * u(rng),
                                         0.3 * u(rng), 0.001 * u(rng), 0.001 * u(rng),
                                         0.5 * u(rng), 0.02 * u(rng), 0.05 * u(rng), 0.1 * u(rng)};
    double pose[6] = {0.4 * u(rng), 0.4 * u(rng), 0.4 * u(rng), 50 * u(rng), 50 * u(rng), 600};
    if (trial == 0) pose[0] = pose[1] = pose[2] = 0;  // the small-angle branch
    double warp[2] = {0.3 * u(rng), 0.3 * u(rng)};
    std::vector<Eigen::Vector3d> obj;
    std::vector<Eigen::Vector2d> img;
    for (int i = 0; i < 12; ++i) {
      obj.emplace_back(80 + 80 * u(rng), 60 + 60 * u(rng), 0);
      img.emplace_back(600 + 300 * u(rng), 500 + 300 * u(rng));
    }
    std::unique_ptr<ceres::CostFunction> view(
        ViewReprojectionCost::Create(obj, img, true, extent, 0.0));
    const int m = view->num_residuals();
    std::vector<double> r(m), ji(m * kNumIntrinsics), jp(m * 6), jw(m * 2);
    const double* params[3] = {intrinsics, pose, warp};
    double* jac[3] = {ji.data(), jp.data(), jw.data()};
    ASSERT_TRUE(view->Evaluate(params, r.data(), jac));
    for (int i = 0; i < 12; ++i) {
      const double xn = extent.Xn(obj[i].x()), yn = extent.Yn(obj[i].y());
      std::unique_ptr<ceres::CostFunction> point(
          PointReprojectionError::Create(obj[i], img[i], Eigen::Vector2d(1 - xn * xn, 1 - yn * yn)));
      double pr[2], pji[2 * kNumIntrinsics], pjp[12], pjw[4];
      double* pjac[3] = {pji, pjp, pjw};
      ASSERT_TRUE(point->Evaluate(params, pr, pjac));
      for (int row = 0; row < 2; ++row) {
        EXPECT_NEAR(r[2 * i + row], pr[row], 1e-9);
        for (int c = 0; c < kNumIntrinsics; ++c)
          EXPECT_NEAR(ji[(2 * i + row) * kNumIntrinsics + c], pji[row * kNumIntrinsics + c],
                      1e-7 * (1 + std::abs(pji[row * kNumIntrinsics + c])));
        for (int c = 0; c < 6; ++c)
          EXPECT_NEAR(jp[(2 * i + row) * 6 + c], pjp[row * 6 + c], 1e-7 * (1 + std::abs(pjp[row * 6 + c])));
        for (int c = 0; c < 2; ++c)
          EXPECT_NEAR(jw[(2 * i + row) * 2 + c], pjw[row * 2 + c], 1e-7 * (1 + std::abs(pjw[row * 2 + c])));
      }
    }
  }
}

}  // namespace
}  // namespace flexvi
