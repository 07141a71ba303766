#include "core/mpeg4/feature_points.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>

namespace ftd::mpeg4 {

namespace {
constexpr std::array<int, 12> kGroupSizes = {0, 0, 14, 14, 6, 4, 4, 1, 10, 15, 10, 6};
}

const std::array<FeaturePointId, kFpCount> kProductFps = {{
    {2, 1},  {2, 2},  {2, 3},  {2, 10},                                  //
    {3, 1},  {3, 2},  {3, 3},  {3, 4},  {3, 5},  {3, 6},  {3, 7},  {3, 8},  //
    {3, 11}, {3, 12},                                                    //
    {4, 1},  {4, 2},  {4, 3},  {4, 4},  {4, 5},  {4, 6},                 //
    {8, 1},  {8, 2},  {8, 3},  {8, 4},  {8, 5},  {8, 6},  {8, 7},  {8, 8},  //
    {9, 1},  {9, 2},  {9, 3},  {9, 15},
}};

const std::array<FeaturePointId, 5> kStablePoints = {{{3, 7}, {3, 8}, {3, 11}, {3, 12}, {9, 15}}};

std::string FeaturePointId::toString() const {
    return std::to_string(group) + "." + std::to_string(index);
}

int groupSize(int group) {
    return (group >= 2 && group <= 11) ? kGroupSizes[static_cast<std::size_t>(group)] : 0;
}

bool isStandard(FeaturePointId id) { return id.index >= 1 && id.index <= groupSize(id.group); }

std::optional<FeaturePointId> parseFeaturePointId(std::string_view text) {
    const auto dot = text.find('.');
    if (dot == std::string_view::npos) return std::nullopt;
    FeaturePointId id;
    const char *b = text.data();
    auto r1 = std::from_chars(b, b + dot, id.group);
    auto r2 = std::from_chars(b + dot + 1, b + text.size(), id.index);
    if (r1.ec != std::errc() || r1.ptr != b + dot || r2.ec != std::errc() ||
        r2.ptr != b + text.size() || !isStandard(id)) {
        return std::nullopt;
    }
    return id;
}

std::optional<std::size_t> productIndex(FeaturePointId id) {
    for (std::size_t i = 0; i < kProductFps.size(); ++i) {
        if (kProductFps[i] == id) return i;
    }
    return std::nullopt;
}

Point &FeaturePoints::at(FeaturePointId id) {
    const auto i = productIndex(id);
    if (!i) std::abort();
    return p_[*i];
}

const Point &FeaturePoints::at(FeaturePointId id) const {
    const auto i = productIndex(id);
    if (!i) std::abort();
    return p_[*i];
}

bool FeaturePoints::allFinite() const {
    for (const Point &p : p_) {
        if (!std::isfinite(p.x) || !std::isfinite(p.y)) return false;
    }
    return true;
}

}  // namespace ftd::mpeg4
