#pragma once
// The 68 MPEG-4 facial animation parameters (ISO/IEC 14496-2), as in shared/mpeg4/faps.tsv, and
// the 31 low-level FAPs this product drives. This is the one place where the standard's y-up,
// face's-own-left model directions are turned into image-space vectors.
// Constant tables: thread-safe to read.

#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

#include "core/common/point.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::mpeg4 {

enum class Fapu { None, IRISD, ES, ENS, MNS, MW, AU };
enum class Direction { None, Up, Down, Left, Right, Forward, Growing, ConcaveUpward };

std::string_view toString(Fapu unit);
std::string_view toString(Direction direction);

struct FapInfo {
    int id = 0;                  // 1..68
    std::string_view name;       // "open_jaw"
    Fapu unit = Fapu::None;      // None for the high-level FAPs 1 and 2
    bool bidirectional = false;  // U (false) or B (true) in the standard
    Direction positive = Direction::None;
    std::string_view fp;         // the feature point(s) it moves, "2.1" or "6.3,6.4"; "" for 1, 2
};

constexpr int kFapCount = 68;
extern const std::array<FapInfo, kFapCount> kFapTable;  // kFapTable[id - 1]

// Requires 1 <= id <= 68 (a bug otherwise: aborts).
const FapInfo &fapInfo(int id);

// The image-space unit vector of a direction in a non-mirrored frontal view: the face's left is
// +x, up is -y. Zero for directions a frontal 2D view cannot observe (forward, growing, ...).
Point imageDirection(Direction direction);

// The 31 FAPs this product extracts and drives, in the order of a FapVector.
constexpr std::size_t kProductFapCount = 31;
extern const std::array<int, kProductFapCount> kProductFaps;
std::optional<std::size_t> productFapIndex(int fapId);

// For each product FAP: the product FP it moves (index into kProductFps) and its image axis.
struct ProductFapGeometry {
    int fapId = 0;
    std::size_t fpIndex = 0;
    Point axis;  // image-space unit vector of the positive direction
    Fapu unit = Fapu::None;
};
extern const std::array<ProductFapGeometry, kProductFapCount> kProductFapGeometry;

}  // namespace ftd::mpeg4
