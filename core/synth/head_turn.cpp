#include "core/synth/head_turn.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <opencv2/core/matx.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/mpeg4/head_pose.hpp"
#include "core/mpeg4/head_pose_3d.hpp"
#include "core/mpeg4/ibug68.hpp"

namespace ftd::synth {

namespace {

// The depth at a point without a landmark: inverse squared distance weights over the 4 nearest
// landmarks `at` (their depth `z` exactly on one of them).
double nearestDepth(Point p, const std::array<Point, mpeg4::kIbugCount> &at, const std::array<double, mpeg4::kIbugCount> &z) {
    constexpr std::size_t kNearest = 4;
    std::array<std::pair<double, double>, mpeg4::kIbugCount> d2z{};
    for (std::size_t i = 0; i < mpeg4::kIbugCount; ++i) {
        const double dx = p.x - at[i].x, dy = p.y - at[i].y;
        d2z[i] = {dx * dx + dy * dy, z[i]};
    }
    std::partial_sort(d2z.begin(), d2z.begin() + kNearest, d2z.end());
    if (d2z[0].first < 1e-12) return d2z[0].second;
    double w = 0, wz = 0;
    for (std::size_t i = 0; i < kNearest; ++i) {
        w += 1.0 / d2z[i].first;
        wz += d2z[i].second / d2z[i].first;
    }
    return wz / w;
}

constexpr std::size_t kFaceCount = mpeg4::kFpCount + texture::kForeheadCount + texture::kCheekCount;

}  // namespace

HeadPose easedToRest(const HeadPose &shown, double dt, double easeSeconds) {
    const double k = std::exp(-std::max(0.0, dt) * 3.0 / std::max(1e-3, easeSeconds));
    return {k * shown.roll, k * shown.yaw, k * shown.pitch};
}

HeadRest::HeadRest(std::size_t window) : window_(std::max<std::size_t>(1, window)) {}

void HeadRest::reset() {
    roll_.clear();
    yaw_.clear();
    pitch_.clear();
    next_ = 0;
}

namespace {
double median(const std::vector<double> &v, std::vector<double> &scratch) {
    scratch = v;
    const auto mid = scratch.begin() + static_cast<std::ptrdiff_t>(scratch.size() / 2);
    std::nth_element(scratch.begin(), mid, scratch.end());
    if (scratch.size() % 2 == 1) return *mid;
    return 0.5 * (*mid + *std::max_element(scratch.begin(), mid));
}
}  // namespace

HeadPose HeadRest::relative(const HeadPose &a) {
    if (roll_.size() < window_) {
        roll_.push_back(a.roll);
        yaw_.push_back(a.yaw);
        pitch_.push_back(a.pitch);
    } else {
        roll_[next_] = a.roll;
        yaw_[next_] = a.yaw;
        pitch_[next_] = a.pitch;
        next_ = (next_ + 1) % window_;
    }
    return {a.roll - median(roll_, scratch_), a.yaw - median(yaw_, scratch_), a.pitch - median(pitch_, scratch_)};
}

HeadTurn::HeadTurn(const mpeg4::FeaturePoints &fps, const std::vector<Point> &control,
                   const mpeg4::IbugLandmarks *landmarks)
    : depth_(control.size(), 0.0) {
    const Point p = 0.5 * (fps.at(9, 15) + fps.at(2, 1));
    pivot_ = {p.x, p.y, 0.0};
    const std::size_t face = std::min(kFaceCount, control.size());
    const auto mean3 = mpeg4::featurePoints3d(mpeg4::kMeanFace3d);
    // The face points' depths, in px, from the mean face posed by the portrait's own yaw.
    auto posed = [&] {
        const auto pose = mpeg4::fitHeadPose3d(*landmarks);
        if (!pose || !(pose->scale > 0)) return false;
        // Depth away from the camera of a mean-face point turned by the portrait's yaw: the third
        // row of Ry(yaw). Its pitch is left out: with no neutral to refer it to, the fit's pitch
        // carries the mean face's own bias (5.6-6.9 degrees on the four frontal portraits of
        // ../shared/data, 21-22 on the Mona Lisa and s10), and the roll does not change a depth.
        ownYaw_ = pose->yaw;
        ownRoll_ = pose->roll;
        const double s = std::sin(pose->yaw), c = std::cos(pose->yaw);
        auto depthOf = [&](const mpeg4::Point3 &m) { return pose->scale * (-s * m.x + c * m.z); };
        std::array<double, mpeg4::kIbugCount> z{};
        for (std::size_t i = 0; i < mpeg4::kIbugCount; ++i) z[i] = depthOf(mpeg4::kMeanFace3d[i]);
        for (std::size_t i = 0; i < face; ++i) {
            depth_[i] = i < mpeg4::kFpCount ? depthOf(mean3[i]) : nearestDepth(control[i], *landmarks, z);
        }
        return true;
    };
    // ... or from the frontal mean face, the portrait's points mapped onto it by the similarity
    // of the stable FPs.
    auto frontal = [&] {
        mpeg4::FeaturePoints meanXy;
        for (std::size_t k = 0; k < mpeg4::kFpCount; ++k) meanXy[k] = {mean3[k].x, mean3[k].y};
        auto toMean = mpeg4::fitPose(fps, meanXy);
        if (!toMean || !(toMean->scale > 0)) return false;
        const double pxPerUnit = 1.0 / toMean->scale;
        // The roll from the outer eye corners' line: the stable FPs' similarity also turns with a
        // yaw (the nose slides across the face), 7 degrees on a face turned by 25.
        const Point eyeLine = fps.at(3, 7) - fps.at(3, 8);
        ownRoll_ = std::atan2(eyeLine.y, eyeLine.x);
        std::array<Point, mpeg4::kIbugCount> meanAt{};
        std::array<double, mpeg4::kIbugCount> meanDepth{};
        for (std::size_t i = 0; i < mpeg4::kIbugCount; ++i) {
            meanAt[i] = {mpeg4::kMeanFace3d[i].x, mpeg4::kMeanFace3d[i].y};
            meanDepth[i] = mpeg4::kMeanFace3d[i].z;
        }
        for (std::size_t i = 0; i < face; ++i) {
            const double z = i < mpeg4::kFpCount ? mean3[i].z : nearestDepth(toMean->apply(control[i]), meanAt, meanDepth);
            depth_[i] = z * pxPerUnit;
        }
        return true;
    };
    if (!(landmarks && posed()) && !frontal()) return;
    double rim = 0;
    for (std::size_t i = mpeg4::kFpCount; i < face; ++i) rim += depth_[i];
    if (face > mpeg4::kFpCount) pivot_.z = rim / static_cast<double>(face - mpeg4::kFpCount);
    pitchDepth_ = depth_[*mpeg4::productIndex({2, 1})];
    for (std::size_t i = face; i < depth_.size(); ++i) depth_[i] = pivot_.z;
}

std::vector<Point> HeadTurn::turned(const std::vector<Point> &points, const HeadPose &pose) const {
    std::vector<Point> out = points;
    if (pose.still()) return out;
    const double cr = std::cos(pose.roll), sr = std::sin(pose.roll);
    const double cy = std::cos(pose.yaw), sy = std::sin(pose.yaw);
    const double cp = std::cos(pose.pitch), sp = std::sin(pose.pitch);
    // R = Rz(roll) Ry(yaw) Rx(pitch), about the head's own axes: for a portrait posed Rz(q) Ry(t)
    // (its own roll q and yaw t), O R O^T with O = Rz(q) Ry(t) in the camera's. A three-quarter
    // head nods about its own ear-to-ear axis (about the camera's x its far side would rise
    // against its near one, a tilt), and a tilted head shakes about its own neck: about the
    // camera's vertical, the features of s10 (tilted 11 degrees) slid along its face's down as
    // it turned, and the chin rose and fell on every shake (its jaw_drop asked of the FPs
    // followed d3's at r 0.74, 0.95 with the head still).
    cv::Matx33d r(cr * cy, cr * sy * sp - sr * cp, cr * sy * cp + sr * sp,  //
                  sr * cy, sr * sy * sp + cr * cp, sr * sy * cp - cr * sp,  //
                  -sy, cy * sp, cy * cp);
    const double cq = std::cos(ownRoll_), sq = std::sin(ownRoll_);
    if (ownYaw_ != 0 || ownRoll_ != 0) {
        const double ct = std::cos(ownYaw_), st = std::sin(ownYaw_);
        const cv::Matx33d own = cv::Matx33d(cq, -sq, 0, sq, cq, 0, 0, 0, 1) * cv::Matx33d(ct, 0, st, 0, 1, 0, -st, 0, ct);
        r = own * r * own.t();
    }
    const double r00 = r(0, 0), r01 = r(0, 1), r10 = r(1, 0), r11 = r(1, 1);
    // The depth's share along the face's own across and down (the image's when it is upright),
    // each about its own pivot depth: the rim's across, the chin's down.
    const double across = cq * r(0, 2) + sq * r(1, 2), down = -sq * r(0, 2) + cq * r(1, 2);
    const std::size_t face = std::min({kFaceCount, out.size(), depth_.size()});
    for (std::size_t i = 0; i < face; ++i) {
        const double dx = out[i].x - pivot_.x, dy = out[i].y - pivot_.y;
        const double ox = across * (depth_[i] - pivot_.z), oy = down * (depth_[i] - pitchDepth_);
        out[i] = {pivot_.x + r00 * dx + r01 * dy + cq * ox - sq * oy, pivot_.y + r10 * dx + r11 * dy + sq * ox + cq * oy};
    }
    return out;
}

}  // namespace ftd::synth
