// Calibrates a synthetic camera with the installed flexvi and checks it against the truth;
// exits 0 when every check holds.
#include <cmath>
#include <cstdio>

#include "flexvi/calib/mono_calibration.h"
#include "flexvi/core/error.h"
#include "flexvi/synth/projected_views.h"
#include "flexvi/synth/render.h"
#include "flexvi/target/pattern.h"

int main() {
  const flexvi::Camera truth = flexvi::ExampleCamera();
  const flexvi::Pattern pattern = flexvi::Pattern::Parse("chessboard:9x7:20");
  const auto views = flexvi::ProjectedViews(truth, pattern, 15, 0.1, 3);
  flexvi::MonoCalibrationOptions o;
  o.std_dev_options.method = flexvi::StdDevMethod::kCovariance;
  const auto r = flexvi::CalibrateCamera(views, truth.width(), truth.height(), o);
  int failures = 0;
  for (int i = 0; i < 4; ++i) {
    const double error = r.camera.params()[i] - truth.params()[i];
    const bool ok = std::abs(error) < 5 * r.std_dev[i];
    std::printf("%s %.3f (truth %.3f, std dev %.3f) %s\n", flexvi::IntrinsicNames()[i], r.camera.params()[i],
                truth.params()[i], r.std_dev[i], ok ? "ok" : "FAIL");
    failures += !ok;
  }
  try {
    flexvi::Pattern::Parse("chessboard:9x7");
    ++failures;
    std::printf("a malformed pattern was accepted: FAIL\n");
  } catch (const flexvi::Error& e) {
    std::printf("flexvi::Error as expected: %s\n", e.what());
  }
  return failures == 0 ? 0 : 1;
}
