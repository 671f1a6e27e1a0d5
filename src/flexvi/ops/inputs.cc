#include "flexvi/ops/inputs.h"

#include "flexvi/pipeline/image_sets.h"

namespace flexvi::ops {

std::vector<std::pair<std::string, std::string>> StereoImagesRequest::Pairs(
    std::vector<std::string>* unmatched) const {
  return StereoImagePairs(left, right, pairs, unmatched);
}

}  // namespace flexvi::ops
