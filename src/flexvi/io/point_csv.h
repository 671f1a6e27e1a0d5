// Pixel pairs for triangulation: one "xl,yl,xr,yr" line each (commas, or blanks between
// the four numbers), '#' comments, an optional header line of names first.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace flexvi {

// Throws flexvi::Error naming the line for anything but four finite numbers (each of
// magnitude below 1e7 pixels) on a line.
std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> ParsePointPairsCsv(const std::string& text,
                                                                           const std::string& source);

}  // namespace flexvi
