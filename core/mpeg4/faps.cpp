#include "core/mpeg4/faps.hpp"

#include <algorithm>

#include "core/mpeg4/head_pose.hpp"

namespace ftd::mpeg4 {

FapVector extractFaps(const FeaturePoints &posed, const FeaturePoints &neutral,
                      const Fapus &fapus) {
    FapVector f{};
    for (std::size_t i = 0; i < kProductFapCount; ++i) {
        const ProductFapGeometry &g = kProductFapGeometry[i];
        const Point d = posed[g.fpIndex] - neutral[g.fpIndex];
        f[i] = (d.x * g.axis.x + d.y * g.axis.y) / fapus.of(g.unit);
    }
    return f;
}

Result<FapVector> extractFapsFromFrame(const FeaturePoints &frame, const FeaturePoints &neutral,
                                       const Fapus &fapus) {
    auto posed = removePose(frame, neutral);
    if (!posed) return posed.error();
    return extractFaps(posed->points, neutral, fapus);
}

FeaturePoints applyFaps(const FeaturePoints &neutral, const Fapus &fapus, const FapVector &faps) {
    FeaturePoints out = neutral;
    for (std::size_t i = 0; i < kProductFapCount; ++i) {
        const ProductFapGeometry &g = kProductFapGeometry[i];
        out[g.fpIndex] += (faps[i] * fapus.of(g.unit)) * g.axis;
    }
    return out;
}

namespace {
// The FAPs in `unit` rescaled by the two faces' ratio of that unit to their eye separation.
FapVector unitByEyeSeparation(const FapVector &faps, Fapu unit, double fromUnit, double fromEs,
                              double toUnit, double toEs) {
    FapVector out = faps;
    if (!(fromUnit > 0 && fromEs > 0 && toUnit > 0 && toEs > 0)) return out;  // not measured
    const double k = std::clamp((fromUnit / fromEs) / (toUnit / toEs), 0.5, 2.0);
    for (std::size_t i = 0; i < kProductFapCount; ++i) {
        if (kProductFapGeometry[i].unit == unit) out[i] *= k;
    }
    return out;
}
}  // namespace

FapVector mnsByEyeSeparation(const FapVector &faps, const Fapus &from, const Fapus &to) {
    return unitByEyeSeparation(faps, Fapu::MNS, from.mns, from.es, to.mns, to.es);
}

FapVector ensByEyeSeparation(const FapVector &faps, const Fapus &from, const Fapus &to) {
    return unitByEyeSeparation(faps, Fapu::ENS, from.ens, from.es, to.ens, to.es);
}

FapVector lidsByEyeSeparation(const FapVector &faps, const Fapus &from, const Fapus &to) {
    FapVector out = faps;
    if (!(from.irisd > 0 && from.es > 0 && to.irisd > 0 && to.es > 0))
        return out;  // units not measured
    const double k = std::min((from.irisd / from.es) / (to.irisd / to.es), 2.0);
    if (!(k > 1)) return out;
    // Each eye's upper lid (close_t_*: down closes) and lower lid (close_b_*: up closes).
    constexpr int kEyes[2][2] = {{19, 21}, {20, 22}};
    for (const auto &eye : kEyes) {
        double &upper = out[*productFapIndex(eye[0])], &lower = out[*productFapIndex(eye[1])];
        upper *= k;
        lower *= k;
        const double closing = std::max(upper, 0.0) + std::max(lower, 0.0);
        if (closing > 1024) {
            const double s = 1024 / closing;
            if (upper > 0) upper *= s;
            if (lower > 0) lower *= s;
        }
    }
    return out;
}

}  // namespace ftd::mpeg4
