#include "flexvi/calib/remap.h"

#include <gtest/gtest.h>

#include "flexvi/core/error.h"
#include "flexvi/synth/render.h"

namespace flexvi {
namespace {

// Maps are the camera's size: a camera file may declare 100000 x 100000, so sizes over the
// image limit are refused before anything is allocated (20000 x 20000 reached 3 GB).
TEST(RemapTest, MapsOverTheImageLimitAreRefused) {
  const Camera example = ExampleCamera();
  const Camera huge(20000, 20000, example.model(), example.params());
  EXPECT_THROW(MakeUndistortMaps(huge), Error);
  StereoRig rig;
  rig.left = rig.right = huge;
  rig.T_right_left = Rigid3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-250, 0, 0));
  EXPECT_THROW(MakeRectifyMaps(rig), Error);
  EXPECT_EQ(MakeUndistortMaps(example).map_x.cols(), 1360);
}

}  // namespace
}  // namespace flexvi
