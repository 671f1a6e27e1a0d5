// Sub-pixel chessboard corners by point symmetry: around an X-corner the image is
// symmetric under a half turn, I(q + d) = I(q - d), and stays so under blur (a symmetric
// point-spread function), local affine foreshortening and printer ink spread (black
// squares printed slightly larger), which break the straight-edges-through-the-corner
// assumption of cv::cornerSubPix. The corner q minimises
//   sum_d w(d) (I(q + d) - I(q - d) - 2 g.d)^2
// over the window (g absorbs a linear lighting gradient), by Gauss-Newton.
// The idea: L. Lucchese, S. K. Mitra, "Using saddle points for subpixel feature detection
// in camera calibration targets", APCCAS 2002 (a saddle model), and the point-symmetry
// criterion of A. Duda, U. Frese, "Accurate detection and localization of checkerboard
// corners for calibration", BMVC 2018.
#pragma once

#include <vector>

#include <opencv2/core.hpp>


namespace flexvi {

struct SymmetricCornerOptions {
  double max_shift_px = 3.0;    // a corner that moves farther keeps its start (failed)
  int max_iterations = 20;
  double stop_step_px = 1e-4;   // stop when a step is shorter
  void Check() const;
};

class SymmetricCornerRefiner {
 public:
  // `grey`: 8-bit or float, one channel (smooth it first if it is noisy); it must outlive
  // the refiner (it is not copied).
  SymmetricCornerRefiner(const cv::Mat& grey, const SymmetricCornerOptions& options);
  // Refines `corner` with a (2 h + 1)^2 window (Gaussian weights, sigma h / 2). False, and
  // `corner` unchanged, when it does not converge or the window leaves the image.
  // Not thread-safe: one refiner per thread (it keeps work buffers and weight tables).
  bool Refine(cv::Point2f* corner, int half_window_px) const;

 private:
  // The half window's offsets d (each pair +-d once: rows dy = 1..h whole, row 0 dx > 0),
  // flattened row by row, with their Gaussian weights and the weights' constant sums.
  struct Window {
    std::vector<float> w, wu, wv;    // w(d), w(d) dx, w(d) dy
    std::vector<int> index;          // into a (2 h + 3)^2 grid centred on the corner
    double suu = 0, suv = 0, svv = 0;  // sums of w dx^2, w dx dy, w dy^2
  };
  const Window& WindowFor(int h) const;

  cv::Mat image_;
  SymmetricCornerOptions options_;
  mutable std::vector<Window> windows_;  // by h, built on first use
  mutable std::vector<float> patch_, grid_b_, grid_s_, grid_d_, jx_, jy_, r_;
};

}  // namespace flexvi
