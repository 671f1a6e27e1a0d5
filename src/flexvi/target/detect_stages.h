#pragma once
// The stages of DetectInImage's chessboard path (cv::findChessboardCorners, then the
// refinements), each a function that a test can call alone. DetectInImage (detect.cc) runs
// them in this order: FindChessboard (SearchReducedScale, else SearchGatedFullSize),
// SmoothAroundCorners, SubPixRefine, SymmetricHalfWindows and SymmetricRefine, then
// FinishDetection (the count check and CanonicaliseOrder). Internal: carries OpenCV types.
#include <vector>

#include <opencv2/core.hpp>

#include "flexvi/target/detect.h"

namespace flexvi::detect_stages {

// Corners found in an image reduced by 1 / `scale`, moved to full-image pixels (pixel
// centres: x_full = (x_small + 0.5) * scale - 0.5).
void ToFullImagePixels(double scale, std::vector<cv::Point2f>* corners);

// The integer reduction that brings an image's longer side `side_px` to at most
// `max_side_px`: ceil(side_px / max_side_px).
int ReductionFactor(int side_px, int max_side_px);

// The reduced-scale search: the image reduced by ReductionFactor (pixel blocks averaged,
// cv::resize's fast path), OpenCV's search there, the corners in full-image pixels. False
// (and `corners` unspecified) where OpenCV does not find the board.
bool SearchReducedScale(const cv::Mat& grey, const cv::Size& size, int max_side_px,
                        std::vector<cv::Point2f>* corners);

// The gated full-size search: OpenCV's search at exactly `max_side_px` (the gate), then at
// full size where the gate found the board; the gate's corners (in full-image pixels) where
// the full-size search fails. False where the gate does not find the board.
bool SearchGatedFullSize(const cv::Mat& grey, const cv::Size& size, int max_side_px,
                         std::vector<cv::Point2f>* corners);

// OpenCV's search, gated by a search at a reduced scale (DetectorOptions::max_search_side_px):
// at full size for images no larger than it (or with it 0); else SearchReducedScale (unless
// search_full_resolution), then SearchGatedFullSize.
bool FindChessboard(const cv::Mat& grey, const cv::Size& size, const DetectorOptions& options,
                    std::vector<cv::Point2f>* corners);

// The corners' bounding box grown by `margin_px` each way, within the image: pixels
// int(min) - margin_px to int(max) + margin_px inclusive (coordinates truncated to int).
cv::Rect CornersBox(const std::vector<cv::Point2f>& corners, int margin_px, const cv::Size& image);

// The image the refinements read: `grey` itself when subpix_blur_sigma_px is 0, else a copy
// smoothed (Gaussian, that sigma) only inside CornersBox with a margin of
// max(subpix_half_window, symmetric_max_half_window) + 16 px, wider than either window. The
// box is smoothed isolated (BORDER_ISOLATED), so that more than the kernel's radius inside
// it the pixels equal the whole image's smoothing (OpenCV's bit-exact 8-bit path).
cv::Mat SmoothAroundCorners(const cv::Mat& grey, const std::vector<cv::Point2f>& corners,
                            const DetectorOptions& options);

// cv::cornerSubPix on `refine_on` with the options' half window, epsilon and iterations.
void SubPixRefine(const cv::Mat& refine_on, const DetectorOptions& options, std::vector<cv::Point2f>* corners);

// Each corner's point-symmetry window (half size, pixels): symmetric_window_fraction of the
// distance to its nearest grid neighbour (row-major corners of a `size` grid), truncated to
// int, at most symmetric_max_half_window.
std::vector<int> SymmetricHalfWindows(const std::vector<cv::Point2f>& corners, const cv::Size& size,
                                      const DetectorOptions& options);

// The point-symmetry refinement (SymmetricCornerRefiner) of each corner in its window; a
// corner whose refinement fails keeps its place.
void SymmetricRefine(const cv::Mat& refine_on, const std::vector<int>& half_windows,
                     std::vector<cv::Point2f>* corners);

// The refinements in order: SmoothAroundCorners, SubPixRefine, and (when
// symmetric_refinement) SymmetricHalfWindows from the cornerSubPix corners, SymmetricRefine.
void RefineChessboardCorners(const cv::Mat& grey, const cv::Size& size, const DetectorOptions& options,
                             std::vector<cv::Point2f>* corners);

// The final checks of a pattern without ids: found only with every point of the pattern,
// then numbered canonically (CanonicaliseOrder); else the reason "target KIND CxR not found".
Detection FinishDetection(const Pattern& pattern, const cv::Size& image, bool found,
                          const std::vector<cv::Point2f>& corners);

}  // namespace flexvi::detect_stages
