// flexvi triangulate: 3D points (left camera frame) from pixel pairs in a CSV file
// (xl,yl,xr,yr per line), or of the target's points in image pairs; a CSV on stdout
// (x_UNIT,y_UNIT,z_UNIT,epipolar_px) (ops/triangulate.h).
#include "flexvi/ops/triangulate.h"

#include <cstdio>
#include <memory>

#include "common.h"
#include "option_binding.h"

namespace flexvi::app {

void AddTriangulate(CLI::App* app) {
  auto request = std::make_shared<ops::TriangulateRequest>();
  auto* cmd = app->add_subcommand(
      "triangulate", "3D points from pixel pairs, with their epipolar error");
  BindOptions(cmd, request.get());
  // The pattern is needed exactly where images are detected.
  for (const char* images : {"--left", "--right", "--pairs"})
    cmd->get_option(images)->needs("--pattern");
  cmd->callback([request]() {
    // Every point first, printed together: an error on one leaves stdout and stderr
    // clean.
    const ops::TriangulateResult r = ops::Run(*request, DetectionProgress);
    Info("points in the left camera's frame (" + r.unit +
         "); epipolar_px: the right pixel's distance from its "
         "epipolar line");
    std::fputs(ops::ToCsv(r).c_str(), stdout);
  });
}

}  // namespace flexvi::app
