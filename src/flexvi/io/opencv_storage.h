// Reading OpenCV FileStorage files (YAML, XML, JSON) that come from users: the text is
// checked before OpenCV's recursive parser sees it (size, nesting depth), and values are
// read with their type and size checked, so that a hostile file gives a flexvi::Error
// naming the file and the key instead of a crash or a raw OpenCV assertion.
#pragma once

#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace flexvi {

// Limits of what the readers accept (a camera or stereo file is a few kB, depth 3).
constexpr size_t kMaxStorageFileBytes = 1 << 20;
constexpr int kMaxStorageNesting = 64;

// Throws flexvi::Error unless `text` is at most kMaxStorageFileBytes and nests
// brackets, XML elements, block-sequence dashes and indentation at most
// kMaxStorageNesting deep (indentation: at most 4 columns a level).
void CheckStorageShape(const std::string& text, const std::string& source);

// Opens `text` (the contents of `source`) after CheckStorageShape.
cv::FileStorage OpenStorage(const std::string& text, const std::string& source);

// The matrix under `key`: rows x cols (-1: any count up to 16), finite doubles. Throws
// flexvi::Error naming `key` when it is absent, of another size, or not numbers.
Eigen::MatrixXd ReadStorageMatrix(const cv::FileStorage& fs, const std::string& key, int rows,
                                  int cols, const std::string& source);
// An integer under `key` in [min, max]; `found` false (and 0) when absent.
int ReadStorageInt(const cv::FileStorage& fs, const std::string& key, int min, int max,
                   const std::string& source, bool* found);
// A string under `key` (empty when absent), refused when not a short printable word.
std::string ReadStorageWord(const cv::FileStorage& fs, const std::string& key,
                            const std::string& source);

}  // namespace flexvi
