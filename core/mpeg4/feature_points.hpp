#pragma once
// MPEG-4 feature points (ISO/IEC 14496-2 FBA): ids of all standard groups, the 32-point set this
// product tracks, and FeaturePoints, a value type holding the 32 positions of one face.
//
// Left and right are the face's own: in a non-mirrored frontal image the face's left (odd index)
// is on the image's right. Positions are image coordinates (core/common/point.hpp).
// Everything here is a plain value or constant table: thread-safe to read.

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "core/common/point.hpp"

namespace ftd::mpeg4 {

struct FeaturePointId {
    int group = 0;  // 2..11
    int index = 0;  // 1-based within its group

    std::string toString() const;  // "3.5"
    friend bool operator==(FeaturePointId a, FeaturePointId b) {
        return a.group == b.group && a.index == b.index;
    }
    friend bool operator!=(FeaturePointId a, FeaturePointId b) { return !(a == b); }
};

// Parses "3.5"; nullopt unless it names a standard feature point.
std::optional<FeaturePointId> parseFeaturePointId(std::string_view text);

// The number of points in each standard group 2..11 (2: chin, jaw and inner lip; 3: eyes;
// 4: brows; 5: cheeks; 6: tongue; 7: head rotation centre; 8: outer lip; 9: nose; 10: ears;
// 11: hairline and head top). 84 points in all.
int groupSize(int group);  // 0 for a group that does not exist
bool isStandard(FeaturePointId id);
constexpr int kStandardFeaturePointCount = 84;

// The 32 feature points this product tracks, in a fixed order that FeaturePoints indexes.
constexpr std::size_t kFpCount = 32;
extern const std::array<FeaturePointId, kFpCount> kProductFps;

// Index of a product FP in kProductFps, or nullopt when the product does not track it.
std::optional<std::size_t> productIndex(FeaturePointId id);

// Points that move with the head, not with expression: used to remove head pose.
extern const std::array<FeaturePointId, 5> kStablePoints;  // 3.7 3.8 3.11 3.12 9.15

// The 32 positions of one face in image coordinates.
class FeaturePoints {
public:
    FeaturePoints() = default;
    explicit FeaturePoints(const std::array<Point, kFpCount> &p) : p_(p) {}

    Point &operator[](std::size_t i) { return p_[i]; }
    const Point &operator[](std::size_t i) const { return p_[i]; }
    // Requires id to be one of kProductFps (a bug otherwise: aborts).
    Point &at(FeaturePointId id);
    const Point &at(FeaturePointId id) const;
    Point &at(int group, int index) { return at(FeaturePointId{group, index}); }
    const Point &at(int group, int index) const { return at(FeaturePointId{group, index}); }

    const std::array<Point, kFpCount> &points() const { return p_; }
    std::array<Point, kFpCount> &points() { return p_; }

    bool allFinite() const;
    friend bool operator==(const FeaturePoints &a, const FeaturePoints &b) { return a.p_ == b.p_; }

private:
    std::array<Point, kFpCount> p_{};
};

}  // namespace ftd::mpeg4
