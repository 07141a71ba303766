#include "core/face/face_features.hpp"

#include <cmath>

namespace ftd::face {

namespace {

constexpr const char *kNames[kFeatureCount] = {
    "eye_left",   "eye_right",   "eye_both",      "brow_inner", "brow_outer", "brow_left",
    "brow_right", "mouth_open",  "mouth_width",   "mouth_corners", "jaw_drop", "head_roll",
};
constexpr double kPi = 3.14159265358979323846;
constexpr double kRollMovedDegrees = 1.0;

Point mean(const mpeg4::IbugLandmarks &l, std::initializer_list<int> idx) {
    Point s{0, 0};
    for (int i : idx) s += l[static_cast<std::size_t>(i)];
    return (1.0 / static_cast<double>(idx.size())) * s;
}

}  // namespace

const char *featureName(Feature f) { return kNames[static_cast<std::size_t>(f)]; }
const char *featureName(std::size_t index) { return index < kFeatureCount ? kNames[index] : "?"; }

namespace {

// The points the features are read from (every feature is linear in them, or a distance).
struct FeatureSites {
    Point eyeR, eyeL;              // the eyes' centres
    Point outerR, outerL;          // the outer eye corners (36, 45)
    Point origin;                  // the mean of the four eye corners
    Point upperL, lowerL, upperR, lowerR;  // the lids' middles
    Point browInnerR, browInnerL, browOuterR, browOuterL, browL, browR;
    Point lipsUpper, lipsLower;    // the inner lips' middles
    Point cornerR, cornerL;        // the outer mouth corners (48, 54)
    Point chin;
};

std::optional<FeatureVector> featuresAt(const FeatureSites &s) {
    const double iod = distance(s.eyeR, s.eyeL);
    const Point axis = s.outerL - s.outerR;
    const double axisLen = norm(axis);
    if (!(iod >= 1.0) || !(axisLen >= 1.0)) return std::nullopt;
    const Point ex = (1.0 / axisLen) * axis;
    const Point ey{-ex.y, ex.x};  // down the face in image coordinates (y down)
    // Height below the eye-corner line, and the down-the-face component of a difference.
    auto below = [&](Point p) { return ((p.x - s.origin.x) * ey.x + (p.y - s.origin.y) * ey.y) / iod; };
    auto down = [&](Point a, Point b) { return ((b.x - a.x) * ey.x + (b.y - a.y) * ey.y) / iod; };
    FeatureVector f{};
    auto set = [&](Feature k, double v) { f[static_cast<std::size_t>(k)] = v; };
    const double eL = down(s.upperL, s.lowerL), eR = down(s.upperR, s.lowerR);
    set(Feature::EyeLeft, eL);
    set(Feature::EyeRight, eR);
    set(Feature::EyeBoth, 0.5 * (eL + eR));
    set(Feature::BrowInner, -0.5 * (below(s.browInnerR) + below(s.browInnerL)));
    set(Feature::BrowOuter, -0.5 * (below(s.browOuterR) + below(s.browOuterL)));
    set(Feature::BrowLeft, -below(s.browL));
    set(Feature::BrowRight, -below(s.browR));
    set(Feature::MouthOpen, down(s.lipsUpper, s.lipsLower));
    set(Feature::MouthWidth, distance(s.cornerR, s.cornerL) / iod);
    set(Feature::MouthCorners, -below(0.5 * (s.cornerR + s.cornerL)));
    set(Feature::JawDrop, below(s.chin));
    set(Feature::HeadRoll, std::atan2(axis.y, axis.x) * 180.0 / kPi);
    return f;
}

}  // namespace

std::optional<FeatureVector> measureFeatures(const mpeg4::IbugLandmarks &l) {
    FeatureSites s;
    s.eyeR = mean(l, {36, 37, 38, 39, 40, 41}), s.eyeL = mean(l, {42, 43, 44, 45, 46, 47});
    s.outerR = l[36], s.outerL = l[45];
    s.origin = mean(l, {36, 39, 42, 45});
    // The mean of each lid's two points: the opening is linear in them.
    s.upperL = mean(l, {43, 44}), s.lowerL = mean(l, {47, 46});
    s.upperR = mean(l, {37, 38}), s.lowerR = mean(l, {41, 40});
    s.browInnerR = l[21], s.browInnerL = l[22], s.browOuterR = l[17], s.browOuterL = l[26];
    s.browL = mean(l, {22, 23, 24, 25, 26}), s.browR = mean(l, {17, 18, 19, 20, 21});
    s.lipsUpper = mean(l, {61, 62, 63}), s.lipsLower = mean(l, {67, 66, 65});
    s.cornerR = l[48], s.cornerL = l[54];
    s.chin = l[8];
    return featuresAt(s);
}

std::optional<FeatureVector> featuresOfFps(const mpeg4::FeaturePoints &f) {
    FeatureSites s;
    s.eyeR = f.at(3, 6), s.eyeL = f.at(3, 5);
    s.outerR = f.at(3, 8), s.outerL = f.at(3, 7);
    s.origin = 0.25 * (f.at(3, 8) + f.at(3, 12) + f.at(3, 11) + f.at(3, 7));
    s.upperL = f.at(3, 1), s.lowerL = f.at(3, 3), s.upperR = f.at(3, 2), s.lowerR = f.at(3, 4);
    s.browInnerR = f.at(4, 2), s.browInnerL = f.at(4, 1), s.browOuterR = f.at(4, 6), s.browOuterL = f.at(4, 5);
    s.browL = (1.0 / 3) * (f.at(4, 1) + f.at(4, 3) + f.at(4, 5));
    s.browR = (1.0 / 3) * (f.at(4, 2) + f.at(4, 4) + f.at(4, 6));
    s.lipsUpper = f.at(2, 2), s.lipsLower = f.at(2, 3);
    s.cornerR = f.at(8, 4), s.cornerL = f.at(8, 3);
    s.chin = f.at(2, 1);
    return featuresAt(s);
}


std::array<FollowStat, kFeatureCount> followStats(const std::vector<std::optional<FeatureVector>> &p,
                                                  const std::vector<std::optional<FeatureVector>> &a,
                                                  double movedThreshold) {
    std::array<FollowStat, kFeatureCount> out{};
    const std::size_t n = std::min(p.size(), a.size());
    for (std::size_t k = 0; k < kFeatureCount; ++k) {
        double sp = 0, sa = 0;
        int m = 0;
        for (std::size_t i = 0; i < n; ++i) {
            if (!p[i] || !a[i]) continue;
            sp += (*p[i])[k], sa += (*a[i])[k], ++m;
        }
        FollowStat &s = out[k];
        s.frames = m;
        if (m < 2) continue;
        const double mp = sp / m, ma = sa / m;
        double vpp = 0, vaa = 0, vpa = 0;
        for (std::size_t i = 0; i < n; ++i) {
            if (!p[i] || !a[i]) continue;
            const double dp = (*p[i])[k] - mp, da = (*a[i])[k] - ma;
            vpp += dp * dp, vaa += da * da, vpa += dp * da;
        }
        s.sdPerformer = std::sqrt(vpp / m);
        s.sdAvatar = std::sqrt(vaa / m);
        if (vpp > 0 && vaa > 0) s.r = vpa / std::sqrt(vpp * vaa);
        if (vpp > 0) s.gain = vpa / vpp;
        const double threshold = k == static_cast<std::size_t>(Feature::HeadRoll) ? kRollMovedDegrees : movedThreshold;
        s.moved = s.sdPerformer >= threshold;
    }
    return out;
}

}  // namespace ftd::face
