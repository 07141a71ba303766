#include "core/synth/mouth.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "core/synth/curve.hpp"
#include "core/synth/skin.hpp"

namespace ftd::synth {

namespace {

double opening(const mpeg4::FeaturePoints &f, Point down) {
    const Point d = f.at(2, 3) - f.at(2, 2);
    return d.x * down.x + d.y * down.y;
}

// A mouth's own coordinates, so that one open mouth maps onto another of any shape: u the share of
// the way from the left corner to the right one, v the share of the way from the upper inner lip
// to the lower one at that u (0 on the upper lip, 1 on the lower; outside [0, 1] the lips
// themselves). Each inner lip is the parabola through the corners and its mid-point, as the
// cavity's outline is drawn. The four points' perspective map was used before: a smile lifts the
// corners to the upper lip's height, the performer's quadrilateral then degenerates to a
// triangle and the map sent the whole cavity to a smear of lip and skin (d0 x s1: the
// portrait's smile showed no teeth, and dlib read a fifth of the opening).
class MouthFrame {
public:
    MouthFrame(Point left, Point top, Point right, Point bottom) : origin_(left) {
        const Point a = right - left;
        width_ = norm(a);
        across_ = width_ > 0 ? Point{a.x / width_, a.y / width_} : Point{1, 0};
        down_ = {-across_.y, across_.x};
        std::tie(ut_, st_) = local(top);
        std::tie(ub_, sb_) = local(bottom);
    }
    // (u, v) of an image point.
    std::pair<double, double> coordinates(Point p) const {
        const auto [u, s] = local(p);
        const double uc = std::clamp(u, 0.0, 1.0);
        const double top = curve(uc, ut_, st_), h = curve(uc, ub_, sb_) - top;
        const double v = h > 1e-3 ? (s - top) / h : (s < top ? -0.5 : 1.5);
        return {u, std::clamp(v, -0.5, 1.5)};
    }
    // The image point at (u, v).
    Point at(std::pair<double, double> uv) const {
        const auto [u, v] = uv;
        const double uc = std::clamp(u, 0.0, 1.0);
        const double top = curve(uc, ut_, st_), bottom = curve(uc, ub_, sb_);
        const double s = top + v * (bottom - top);
        return origin_ + (u * width_) * across_ + s * down_;
    }

private:
    std::pair<double, double> local(Point p) const {
        const Point q = p - origin_;
        return {width_ > 0 ? (q.x * across_.x + q.y * across_.y) / width_ : 0.5, q.x * down_.x + q.y * down_.y};
    }
    // The parabola through (0, 0), (um, sm) and (1, 0), at u.
    static double curve(double u, double um, double sm) {
        um = std::clamp(um, 0.05, 0.95);
        return sm * u * (1 - u) / (um * (1 - um));
    }
    Point origin_, across_, down_;
    double width_ = 0, ut_ = 0.5, st_ = 0, ub_ = 0.5, sb_ = 0;
};

}  // namespace

MouthCavity MouthCavity::create(const TargetFace &t) {
    MouthCavity m;
    const Point eyeLine = t.fps.at(3, 7) - t.fps.at(3, 8);  // image right along the face
    const double len = norm(eyeLine);
    m.down_ = {-eyeLine.y / len, eyeLine.x / len};
    m.neutralOpening_ = opening(t.fps, m.down_);
    m.eyeDistance_ = t.eyeDistance;
    // The lips' mean colour: the outer-lip polygon of the (closed) neutral mouth.
    std::vector<cv::Point> lips;
    for (auto id : {mpeg4::FeaturePointId{8, 4}, {8, 6}, {8, 1}, {8, 5}, {8, 3}, {8, 7}, {8, 2}, {8, 8}}) {
        lips.emplace_back(cvRound(t.fps.at(id).x), cvRound(t.fps.at(id).y));
    }
    cv::Mat mask(t.image.size(), CV_8UC1, cv::Scalar(0));
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{lips}, cv::Scalar(255));
    const cv::Scalar mean = cv::countNonZero(mask) > 0 ? cv::mean(t.image, mask) : cv::Scalar(60, 60, 120);
    m.lip_ = cv::Vec3f(static_cast<float>(mean[0]), static_cast<float>(mean[1]), static_cast<float>(mean[2]));
    // The teeth: the skin's own hue at 60% of its saturation (they are lit by the same light), at
    // 1.4 times its luminance (teeth reflect more than skin), the brightest channel at most 235.
    // A fixed off-white read as grey-blue next to warm skin, and an albedo model of skin gave
    // green teeth on the Mona Lisa's yellow varnish.
    const cv::Scalar face = meanSkinColour(t.image, t.fps, cv::Scalar(150, 160, 190));
    m.skin_ = cv::Vec3f(static_cast<float>(face[0]), static_cast<float>(face[1]), static_cast<float>(face[2]));
    // The portrait's light as a white object would take it: the skin's own hue at 60% of its
    // saturation, with the luminance of grey (luma(tint_) = 1).
    const double faceLuma = std::max(1.0, luma(face));
    for (int c = 0; c < 3; ++c) m.tint_[c] = static_cast<float>(0.6 * face[c] / faceLuma + 0.4);
    double teeth[3];
    for (int c = 0; c < 3; ++c) teeth[c] = 1.4 * faceLuma * m.tint_[c];
    const double top = std::max({teeth[0], teeth[1], teeth[2]});
    const double k = top > 235 ? 235 / top : 1.0;
    for (int c = 0; c < 3; ++c) m.teeth_[c] = static_cast<float>(teeth[c] * k);
    return m;
}

namespace {
// How much darker the copied interior is on its outline than well inside. Measured on d18 x Mona
// Lisa, d14 x s1 and d0 x s42 (the follow report, dlib's inner lips): mouth_open gain 0.23 /
// 0.44 / 0.68 with none, 0.35 / 0.69 / 0.66 at 0.5, 0.41 / 0.71 / 0.66 at 0.6, 0.46 / 0.71 / 0.66
// at 0.7; at 0.7 the outline looked drawn on the s1 photo.
constexpr float kRimShadow = 0.6f;
}  // namespace

double MouthCavity::draw(const mpeg4::FeaturePoints &f, cv::Mat &frame, cv::Rect *touched) const {
    return draw(f, frame, nullptr, nullptr, touched);
}

double MouthCavity::draw(const mpeg4::FeaturePoints &f, cv::Mat &frame, const cv::Mat &performer,
                         const mpeg4::FeaturePoints &performerFps, cv::Rect *touched) const {
    return draw(f, frame, &performer, &performerFps, touched);
}

double MouthCavity::draw(const mpeg4::FeaturePoints &f, cv::Mat &frame, const cv::Mat *performer,
                         const mpeg4::FeaturePoints *pf, cv::Rect *touched) const {
    const double extra = opening(f, down_) - neutralOpening_;
    if (extra < 0.5) return 0;
    // Fades in over the first 4% of the eye distance of opening.
    const double strength = std::min(1.0, extra / (0.04 * eyeDistance_));
    constexpr int kShift = 3;
    std::vector<cv::Point> poly;
    const Point l = f.at(8, 4), r = f.at(8, 3);
    quadraticThrough(l, f.at(2, 2), r, 16, kShift, poly);
    std::vector<cv::Point> lower;
    quadraticThrough(r, f.at(2, 3), l, 16, kShift, lower);
    poly.insert(poly.end(), lower.begin(), lower.end());
    cv::Rect box = cv::boundingRect(poly);
    box = cv::Rect(box.x >> kShift, box.y >> kShift, (box.width >> kShift) + 2, (box.height >> kShift) + 2);
    const int pad = static_cast<int>(std::ceil(0.05 * eyeDistance_)) + 2;
    box = cv::Rect(box.x - pad, box.y - pad, box.width + 2 * pad, box.height + 2 * pad) &
          cv::Rect(cv::Point(0, 0), frame.size());
    if (box.empty()) return 0;
    if (touched) *touched = touched->empty() ? box : (*touched | box);
    for (auto &p : poly) p -= cv::Point(box.x << kShift, box.y << kShift);
    cv::Mat m8(box.size(), CV_8UC1, cv::Scalar(0));
    cv::fillPoly(m8, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255), cv::LINE_AA, kShift);
    // The upper teeth: under the upper inner-lip curve, down to a third of the opening.
    const double teethH = std::min(0.35 * extra, 0.10 * eyeDistance_);
    std::vector<cv::Point> band;
    quadraticThrough(l, f.at(2, 2), r, 16, kShift, band);
    const int n = static_cast<int>(band.size());
    for (int i = n - 1; i >= 0; --i) {
        const double t = static_cast<double>(i) / (n - 1);
        const double h = teethH * (1 - std::pow(2 * t - 1, 4));  // lower at the corners
        band.push_back(band[static_cast<std::size_t>(i)] + cv::Point(cvRound(h * down_.x * (1 << kShift)), cvRound(h * down_.y * (1 << kShift))));
    }
    for (auto &p : band) p -= cv::Point(box.x << kShift, box.y << kShift);
    cv::Mat t8(box.size(), CV_8UC1, cv::Scalar(0));
    cv::fillPoly(t8, std::vector<std::vector<cv::Point>>{band}, cv::Scalar(255), cv::LINE_AA, kShift);
    cv::bitwise_and(t8, m8, t8);
    cv::Mat edge, depth, teeth;
    m8.convertTo(edge, CV_32F, 1.0 / 255);
    t8.convertTo(teeth, CV_32F, 1.0 / 255);
    // A soft edge of about a pixel, and a depth cue that is darkest far from the lips.
    const double soft = 0.6 + 0.008 * eyeDistance_;
    cv::GaussianBlur(edge, edge, cv::Size(), soft);
    cv::GaussianBlur(teeth, teeth, cv::Size(), soft);
    cv::GaussianBlur(edge, depth, cv::Size(), std::max(1.0, 0.25 * extra));
    // The performer's own mouth, where they have one open to copy.
    cv::Mat copied;
    cv::Vec3f gain(1, 1, 1);
    if (performer && pf && !performer->empty() && performer->type() == CV_8UC3) {
        const Point pl = pf->at(8, 4), pr = pf->at(8, 3), pt = pf->at(2, 2), pb = pf->at(2, 3);
        const Point pline = pf->at(3, 7) - pf->at(3, 8);
        const double plen = norm(pline);
        const Point pdown = plen > 0 ? Point{-pline.y / plen, pline.x / plen} : Point{0, 1};
        const double pes = distance(pf->at(3, 5), pf->at(3, 6));
        if (pes > 0 && opening(*pf, pdown) > 0.04 * pes) {
            // Only the performer's mouth is sampled: the curved outline bulges past the four
            // points, where the perspective map extrapolates, and beyond the lips that would
            // fetch the chin, a collar or glasses (seen as a coloured streak on a wide laugh).
            std::vector<cv::Point2f> lips;
            for (auto id : {mpeg4::FeaturePointId{8, 1}, {8, 2}, {8, 3}, {8, 4}, {8, 5}, {8, 6}, {8, 7}, {8, 8}, {2, 2}, {2, 3}}) {
                lips.emplace_back(static_cast<float>(pf->at(id).x), static_cast<float>(pf->at(id).y));
            }
            const cv::Rect crop = cv::boundingRect(lips) & cv::Rect(cv::Point(0, 0), performer->size());
            if (!crop.empty()) {
                cv::Mat mapX(box.size(), CV_32FC1), mapY(box.size(), CV_32FC1);
                const MouthFrame to(l, f.at(2, 2), r, f.at(2, 3)), from(pl, pt, pr, pb);
                for (int y = 0; y < box.height; ++y) {
                    float *mx = mapX.ptr<float>(y), *my = mapY.ptr<float>(y);
                    for (int x = 0; x < box.width; ++x) {
                        const Point q = from.at(to.coordinates({static_cast<double>(box.x + x), static_cast<double>(box.y + y)}));
                        mx[x] = static_cast<float>(q.x - crop.x);
                        my[x] = static_cast<float>(q.y - crop.y);
                    }
                }
                cv::remap((*performer)(crop), copied, mapX, mapY, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
            }
            // The performer's skin by the same quad as the target's, within its bounding box (a
            // whole frame's mask per frame would cost more than the copy).
            std::vector<cv::Point> skin = skinQuad(*pf);
            const cv::Rect sb = cv::boundingRect(skin) & cv::Rect(cv::Point(0, 0), performer->size());
            if (!sb.empty()) {
                for (auto &p : skin) p -= sb.tl();
                cv::Mat sm(sb.size(), CV_8UC1, cv::Scalar(0));
                cv::fillConvexPoly(sm, skin, cv::Scalar(255));
                // The brightness by the two skins' luminance ratio, the colour by the portrait's
                // light alone (tint_, as its drawn teeth): the camera balances its white, so the
                // performer's skin colour is their albedo, and the skins' ratio per channel turned
                // a ruddy performer's white teeth mint-green on s42; but a portrait's cast is its
                // light or its varnish, and without it a child's pink mouth showed lilac on the
                // Mona Lisa's yellow.
                const cv::Scalar ps = cv::mean((*performer)(sb), sm);
                gain = static_cast<float>(
                           std::clamp(luma(skin_) / std::max(1.0, luma(ps)), 0.25, 4.0)) *
                       tint_;
            }
        }
    }
    // Across the mouth, the teeth darken towards the corners (they recede into shadow).
    const Point across = r - l;
    const double width2 = across.x * across.x + across.y * across.y;
    cv::Mat roi = frame(box);
    for (int y = 0; y < box.height; ++y) {
        const float *e = edge.ptr<float>(y), *d = depth.ptr<float>(y), *tt = teeth.ptr<float>(y);
        const uchar *cp = copied.empty() ? nullptr : copied.ptr<uchar>(y);
        uchar *o = roi.ptr<uchar>(y);
        for (int x = 0; x < box.width; ++x) {
            const float a = static_cast<float>(strength) * e[x];
            if (a <= 0) continue;
            const Point q{static_cast<double>(box.x + x) - l.x, static_cast<double>(box.y + y) - l.y};
            const double u = width2 > 0 ? std::clamp((q.x * across.x + q.y * across.y) / width2, 0.0, 1.0) : 0.5;
            const float lit = static_cast<float>(0.85 - 0.55 * std::pow(2 * u - 1, 2));
            const float shade = 0.55f - 0.35f * d[x];
            // The copied interior in the lips' shadow near its outline (`d` is about 0.5 on the
            // outline, 1 well inside): copied at the portrait's smaller size and colour-matched
            // by the skin, the performer's own dark rim was lost, and the cavity read as more lip.
            const float rim = cp ? 1.0f - kRimShadow * (1.0f - std::clamp((d[x] - 0.5f) / 0.4f, 0.0f, 1.0f)) : 1.0f;
            for (int c = 0; c < 3; ++c) {
                const float cavity = shade * lip_[c];
                const float inside = cp ? rim * gain[c] * cp[3 * x + c] : cavity + tt[x] * (lit * teeth_[c] - cavity);
                const float v = o[3 * x + c] + a * (inside - o[3 * x + c]);
                o[3 * x + c] = cv::saturate_cast<uchar>(v);
            }
        }
    }
    return extra;
}

}  // namespace ftd::synth
