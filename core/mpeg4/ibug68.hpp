#pragma once
// The mapping from dlib's iBUG-68 landmarks (0-based) to the 32 product FPs, as given in
// shared/data/README.md. Landmark 36 is the face's right outer eye corner (image left).

#include <array>

#include "core/common/point.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::mpeg4 {

constexpr std::size_t kIbugCount = 68;
using IbugLandmarks = std::array<Point, kIbugCount>;

FeaturePoints fromIbug68(const IbugLandmarks &landmarks);

}  // namespace ftd::mpeg4
