#include "core/mpeg4/fap_table.hpp"

#include <cstdlib>

namespace ftd::mpeg4 {

namespace {
using D = Direction;
using U = Fapu;
constexpr bool kB = true;   // bidirectional
constexpr bool kU = false;  // unidirectional
}  // namespace

const std::array<FapInfo, kFapCount> kFapTable = {{
    {1, "viseme", U::None, kU, D::None, ""},
    {2, "expression", U::None, kU, D::None, ""},
    {3, "open_jaw", U::MNS, kU, D::Down, "2.1"},
    {4, "lower_t_midlip", U::MNS, kB, D::Down, "2.2"},
    {5, "raise_b_midlip", U::MNS, kB, D::Up, "2.3"},
    {6, "stretch_l_cornerlip", U::MW, kB, D::Left, "2.4"},
    {7, "stretch_r_cornerlip", U::MW, kB, D::Right, "2.5"},
    {8, "lower_t_lip_lm", U::MNS, kB, D::Down, "2.6"},
    {9, "lower_t_lip_rm", U::MNS, kB, D::Down, "2.7"},
    {10, "raise_b_lip_lm", U::MNS, kB, D::Up, "2.8"},
    {11, "raise_b_lip_rm", U::MNS, kB, D::Up, "2.9"},
    {12, "raise_l_cornerlip", U::MNS, kB, D::Up, "2.4"},
    {13, "raise_r_cornerlip", U::MNS, kB, D::Up, "2.5"},
    {14, "thrust_jaw", U::MNS, kU, D::Forward, "2.1"},
    {15, "shift_jaw", U::MW, kB, D::Right, "2.1"},
    {16, "push_b_lip", U::MNS, kB, D::Forward, "2.3"},
    {17, "push_t_lip", U::MNS, kB, D::Forward, "2.2"},
    {18, "depress_chin", U::MNS, kB, D::Up, "2.10"},
    {19, "close_t_l_eyelid", U::IRISD, kB, D::Down, "3.1"},
    {20, "close_t_r_eyelid", U::IRISD, kB, D::Down, "3.2"},
    {21, "close_b_l_eyelid", U::IRISD, kB, D::Up, "3.3"},
    {22, "close_b_r_eyelid", U::IRISD, kB, D::Up, "3.4"},
    {23, "yaw_l_eyeball", U::AU, kB, D::Left, "3.5"},
    {24, "yaw_r_eyeball", U::AU, kB, D::Left, "3.6"},
    {25, "pitch_l_eyeball", U::AU, kB, D::Down, "3.5"},
    {26, "pitch_r_eyeball", U::AU, kB, D::Down, "3.6"},
    {27, "thrust_l_eyeball", U::ES, kB, D::Forward, "3.5"},
    {28, "thrust_r_eyeball", U::ES, kB, D::Forward, "3.6"},
    {29, "dilate_l_pupil", U::IRISD, kB, D::Growing, "3.5"},
    {30, "dilate_r_pupil", U::IRISD, kB, D::Growing, "3.6"},
    {31, "raise_l_i_eyebrow", U::ENS, kB, D::Up, "4.1"},
    {32, "raise_r_i_eyebrow", U::ENS, kB, D::Up, "4.2"},
    {33, "raise_l_m_eyebrow", U::ENS, kB, D::Up, "4.3"},
    {34, "raise_r_m_eyebrow", U::ENS, kB, D::Up, "4.4"},
    {35, "raise_l_o_eyebrow", U::ENS, kB, D::Up, "4.5"},
    {36, "raise_r_o_eyebrow", U::ENS, kB, D::Up, "4.6"},
    {37, "squeeze_l_eyebrow", U::ES, kB, D::Right, "4.1"},
    {38, "squeeze_r_eyebrow", U::ES, kB, D::Left, "4.2"},
    {39, "puff_l_cheek", U::ES, kB, D::Left, "5.1"},
    {40, "puff_r_cheek", U::ES, kB, D::Right, "5.2"},
    {41, "lift_l_cheek", U::ENS, kU, D::Up, "5.3"},
    {42, "lift_r_cheek", U::ENS, kU, D::Up, "5.4"},
    {43, "shift_tongue_tip", U::MW, kB, D::Right, "6.1"},
    {44, "raise_tongue_tip", U::MNS, kB, D::Up, "6.1"},
    {45, "thrust_tongue_tip", U::MW, kB, D::Forward, "6.1"},
    {46, "raise_tongue", U::MNS, kB, D::Up, "6.2"},
    {47, "tongue_roll", U::AU, kU, D::ConcaveUpward, "6.3,6.4"},
    {48, "head_pitch", U::AU, kB, D::Down, "7.1"},
    {49, "head_yaw", U::AU, kB, D::Left, "7.1"},
    {50, "head_roll", U::AU, kB, D::Right, "7.1"},
    {51, "lower_t_midlip_o", U::MNS, kB, D::Down, "8.1"},
    {52, "raise_b_midlip_o", U::MNS, kB, D::Up, "8.2"},
    {53, "stretch_l_cornerlip_o", U::MW, kB, D::Left, "8.3"},
    {54, "stretch_r_cornerlip_o", U::MW, kB, D::Right, "8.4"},
    {55, "lower_t_lip_lm_o", U::MNS, kB, D::Down, "8.5"},
    {56, "lower_t_lip_rm_o", U::MNS, kB, D::Down, "8.6"},
    {57, "raise_b_lip_lm_o", U::MNS, kB, D::Up, "8.7"},
    {58, "raise_b_lip_rm_o", U::MNS, kB, D::Up, "8.8"},
    {59, "raise_l_cornerlip_o", U::MNS, kB, D::Up, "8.3"},
    {60, "raise_r_cornerlip_o", U::MNS, kB, D::Up, "8.4"},
    {61, "stretch_l_nose", U::ENS, kB, D::Left, "9.1"},
    {62, "stretch_r_nose", U::ENS, kB, D::Right, "9.2"},
    {63, "raise_nose", U::ENS, kB, D::Up, "9.3"},
    {64, "bend_nose", U::ENS, kB, D::Right, "9.3"},
    {65, "raise_l_ear", U::ENS, kB, D::Up, "10.1"},
    {66, "raise_r_ear", U::ENS, kB, D::Up, "10.2"},
    {67, "pull_l_ear", U::ENS, kB, D::Left, "10.3"},
    {68, "pull_r_ear", U::ENS, kB, D::Right, "10.4"},
}};

const std::array<int, kProductFapCount> kProductFaps = {
    3,  4,  5,  15, 18, 19, 20, 21, 22, 31, 32, 33, 34, 35, 36, 37,
    38, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64};

std::string_view toString(Fapu unit) {
    switch (unit) {
        case Fapu::None: return "-";
        case Fapu::IRISD: return "IRISD";
        case Fapu::ES: return "ES";
        case Fapu::ENS: return "ENS";
        case Fapu::MNS: return "MNS";
        case Fapu::MW: return "MW";
        case Fapu::AU: return "AU";
    }
    return "?";
}

std::string_view toString(Direction direction) {
    switch (direction) {
        case Direction::None: return "-";
        case Direction::Up: return "up";
        case Direction::Down: return "down";
        case Direction::Left: return "left";
        case Direction::Right: return "right";
        case Direction::Forward: return "forward";
        case Direction::Growing: return "growing";
        case Direction::ConcaveUpward: return "concave_upward";
    }
    return "?";
}

const FapInfo &fapInfo(int id) {
    if (id < 1 || id > kFapCount) std::abort();
    return kFapTable[static_cast<std::size_t>(id - 1)];
}

Point imageDirection(Direction direction) {
    switch (direction) {
        case Direction::Left: return {+1.0, 0.0};   // the face's left is the image's right
        case Direction::Right: return {-1.0, 0.0};
        case Direction::Up: return {0.0, -1.0};     // model y up, image y down
        case Direction::Down: return {0.0, +1.0};
        default: return {0.0, 0.0};
    }
}

std::optional<std::size_t> productFapIndex(int fapId) {
    for (std::size_t i = 0; i < kProductFaps.size(); ++i) {
        if (kProductFaps[i] == fapId) return i;
    }
    return std::nullopt;
}

namespace {
std::array<ProductFapGeometry, kProductFapCount> buildGeometry() {
    std::array<ProductFapGeometry, kProductFapCount> g{};
    for (std::size_t i = 0; i < kProductFapCount; ++i) {
        const FapInfo &info = fapInfo(kProductFaps[i]);
        const auto fp = parseFeaturePointId(info.fp);
        const auto idx = fp ? productIndex(*fp) : std::nullopt;
        if (!idx) std::abort();  // table bug: a product FAP must move a product FP
        g[i] = ProductFapGeometry{info.id, *idx, imageDirection(info.positive), info.unit};
    }
    return g;
}
}  // namespace

const std::array<ProductFapGeometry, kProductFapCount> kProductFapGeometry = buildGeometry();

}  // namespace ftd::mpeg4
