#include "core/synth/eyelids.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/photo.hpp>

#include "core/synth/curve.hpp"
#include "core/synth/skin.hpp"

namespace ftd::synth {

namespace {

using mpeg4::FeaturePointId;

struct EyeIds {
    FeaturePointId upper, lower, outer, inner, browInner, browMid, browOuter;
};
// The face's left eye first (image right).
constexpr EyeIds kEyes[2] = {
    {{3, 1}, {3, 3}, {3, 7}, {3, 11}, {4, 1}, {4, 3}, {4, 5}},
    {{3, 2}, {3, 4}, {3, 8}, {3, 12}, {4, 2}, {4, 4}, {4, 6}},
};

constexpr double kStart = 0.2;  // closure at which the lid starts to be drawn
constexpr double kFull = 0.85;  // ... and is fully drawn
constexpr int kShift = 3;       // sub-pixel bits for the polygons
// The lash line of a lid drawn over an eye: a band thickest in the middle (this much of the eye
// distance, most of it above the lid's edge) and tapering to the corners, as lashes lie on a
// closed eye. With only an even line 1.8% of the eye distance wide, dlib's fit read a shut eye
// at 0.02-0.42 of its closing on the seven portraits of ../shared/data, mostly as still open;
// with the band at 0.15-0.62, and the lids' closing over the probes at a least-squares 0.50 of
// the command instead of 0.31 (core/synth/README.md, "The lash band").
constexpr double kLashBand = 0.05;
constexpr double kLashAbove = 0.7;  // the share of the band above the lid's edge
// The band's thickness goes as (4 t (1 - t))^kLashTaper along the lid, t from corner to corner.
constexpr double kLashTaper = 0.6;
// A shut lid's fill is lifted to at least this share of the lid's lit luminance at rest (in the
// skin's hue, litLid_) near the lashes, less and less up to the crease (kLidRamp): the fill comes
// from the surroundings, and under a deep-set brow (the Mona Lisa, s4, Einstein) that is the
// orbit's shadow, so a shut eye was a dark smudge that dlib read as still half open.
constexpr float kLidFloor = 0.8f;
// The floor is whole up to this share of the way from the lash line to the crease, and falls
// linearly to nothing at the crease: a lid lit to the crease was a flat patch with a hard top
// edge against the orbit's shadow on s4 and Einstein.
constexpr float kLidRamp = 0.4f;
// The covered area's top, from corner to corner: its height over the corners' chord goes as
// (4 t (1 - t))^kCoverFullness of the crease's, a half-ellipse (an eyeball's lid is round) rather
// than the parabola (1) it was. The parabola thinned to a sliver towards the corners, where the
// cover's feather left it half transparent, and the portrait's own upper-lid fold, which rises
// steeply from the inner corner, showed through a shut lid as a dark tick (d3's frowns and d14's
// blinks on s42, s1, the Mona Lisa). At 0.15 of the way from a corner the half-ellipse keeps 0.71
// of the crease's height, the parabola 0.51.
constexpr double kCoverFullness = 0.5;

double project(Point d, Point down) { return d.x * down.x + d.y * down.y; }

// The lit skin of a polygon: the mean of its brighter half (a lid band also holds lashes and
// the crease's shadow, which would make a closed lid read as a dark hole).
cv::Vec3f litMeanIn(const cv::Mat &image, const std::vector<cv::Point> &poly, cv::Vec3f fallback) {
    cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(0));
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255), cv::LINE_8, kShift);
    const cv::Rect box = cv::boundingRect(mask);
    if (box.empty()) return fallback;
    std::vector<cv::Vec3f> px;
    for (int y = box.y; y < box.y + box.height; ++y) {
        for (int x = box.x; x < box.x + box.width; ++x) {
            if (!mask.at<uchar>(y, x)) continue;
            const cv::Vec3b v = image.at<cv::Vec3b>(y, x);
            px.emplace_back(v[0], v[1], v[2]);
        }
    }
    if (px.empty()) return fallback;
    std::sort(px.begin(), px.end(), [](const cv::Vec3f &a, const cv::Vec3f &b) { return a[0] + a[1] + a[2] > b[0] + b[1] + b[2]; });
    cv::Vec3f sum(0, 0, 0);
    const std::size_t half = std::max<std::size_t>(1, px.size() / 2);
    for (std::size_t j = 0; j < half; ++j) sum += px[j];
    return sum * (1.0f / static_cast<float>(half));
}

Point browMiddle(const mpeg4::FeaturePoints &f, const EyeIds &e) { return f.at(e.browMid); }

}  // namespace

EyeLids EyeLids::create(const TargetFace &t) {
    EyeLids l;
    l.rest_ = t.image;
    l.restFps_ = t.fps;
    const Point eyeLine = t.fps.at(3, 7) - t.fps.at(3, 8);
    const double len = norm(eyeLine);
    l.down_ = {-eyeLine.y / len, eyeLine.x / len};
    l.eyeDistance_ = t.eyeDistance;
    // The skin's hue the shut lids are lit in; without skin (no pixel in the quad), each lid's own.
    const cv::Scalar skinMean = meanSkinColour(t.image, t.fps, cv::Scalar::all(-1));
    const bool haveSkin = skinMean[0] >= 0;
    for (int k = 0; k < 2; ++k) {
        const EyeIds &e = kEyes[k];
        const auto ks = static_cast<std::size_t>(k);
        l.restOpening_[ks] = std::max(1.0, project(t.fps.at(e.lower) - t.fps.at(e.upper), l.down_));
        // The lid: between the upper lid and the crease, a third of the way up to the brow,
        // inset from the corners.
        const Point o = t.fps.at(e.outer), i = t.fps.at(e.inner), u = t.fps.at(e.upper);
        const Point lidTop = u + 0.33 * (browMiddle(t.fps, e) - u);
        const Point o2 = o + 0.2 * (i - o), i2 = i + 0.2 * (o - i);
        std::vector<cv::Point> band;
        quadraticThrough(o2, lidTop, i2, 12, kShift, band);
        std::vector<cv::Point> lower;
        quadraticThrough(i2, u + project(lidTop - u, l.down_) * 0.25 * l.down_, o2, 12, kShift, lower);
        band.insert(band.end(), lower.begin(), lower.end());
        l.lid_[ks] = litMeanIn(t.image, band, cv::Vec3f(120, 140, 170));
        const cv::Scalar skin =
            haveSkin ? skinMean : cv::Scalar(l.lid_[ks][0], l.lid_[ks][1], l.lid_[ks][2]);
        const double toLid = luma(l.lid_[ks]) / std::max(1.0, luma(skin));
        for (int c = 0; c < 3; ++c)
            l.litLid_[ks][c] = static_cast<float>(std::min(255.0, skin[c] * toLid));
        // The lashes: the darkest quarter of the pixels along the upper lid.
        std::vector<cv::Point> line;
        quadraticThrough(o, u, i, 24, kShift, line);
        std::vector<cv::Vec3f> px;
        for (const cv::Point &p : line) {
            const int x = std::clamp(p.x >> kShift, 0, t.image.cols - 1), y = std::clamp(p.y >> kShift, 0, t.image.rows - 1);
            for (int dy = -1; dy <= 1; ++dy) {
                const int yy = std::clamp(y + dy, 0, t.image.rows - 1);
                const cv::Vec3b v = t.image.at<cv::Vec3b>(yy, x);
                px.emplace_back(v[0], v[1], v[2]);
            }
        }
        std::sort(px.begin(), px.end(), [](const cv::Vec3f &a, const cv::Vec3f &b) { return a[0] + a[1] + a[2] < b[0] + b[1] + b[2]; });
        cv::Vec3f dark(0, 0, 0);
        const std::size_t q = std::max<std::size_t>(1, px.size() / 4);
        for (std::size_t j = 0; j < q; ++j) dark += px[j];
        l.lash_[ks] = dark * (1.0f / static_cast<float>(q));
    }
    return l;
}

double EyeLids::closure(const mpeg4::FeaturePoints &f, int eye) const {
    const EyeIds &e = kEyes[eye];
    const double open = project(f.at(e.lower) - f.at(e.upper), down_);
    return std::clamp(1.0 - open / restOpening_[static_cast<std::size_t>(eye)], 0.0, 1.0);
}

void EyeLids::drawEyeball(int k, const mpeg4::FeaturePoints &f, cv::Mat &frame, cv::Rect *touched) const {
    const EyeIds &e = kEyes[k];
    const Point o0 = restFps_.at(e.outer), i0 = restFps_.at(e.inner);
    const Point o = f.at(e.outer), i = f.at(e.inner), u = f.at(e.upper), lo = f.at(e.lower);
    // The similarity the corners moved by, as a complex factor r: S(p) = o + r (p - o0).
    const Point d0 = i0 - o0, d1 = i - o;
    const double n0 = d0.x * d0.x + d0.y * d0.y;
    if (!(n0 > 0)) return;
    const double rx = (d1.x * d0.x + d1.y * d0.y) / n0, ry = (d1.y * d0.x - d1.x * d0.y) / n0;
    auto carried = [&](Point p) {
        const Point q = p - o0;
        return Point{o.x + rx * q.x - ry * q.y, o.y + ry * q.x + rx * q.y};
    };
    const double drop = project(u - carried(restFps_.at(e.upper)), down_);
    if (!(std::abs(drop) > 0.25)) return;  // the upper lid where it was
    // The opening between the moved lids, the upper one lowered by the lash line's width.
    const double lash = std::max(1.0, 0.018 * eyeDistance_);
    const Point top = project(lo - u, down_) > lash ? u + lash * down_ : lo;
    std::vector<cv::Point> poly;
    quadraticThrough(o, top, i, 16, kShift, poly);
    std::vector<cv::Point> below;
    quadraticThrough(i, lo, o, 16, kShift, below);
    poly.insert(poly.end(), below.begin(), below.end());
    cv::Rect box = cv::boundingRect(poly);
    box = cv::Rect((box.x >> kShift) - 2, (box.y >> kShift) - 2, (box.width >> kShift) + 5, (box.height >> kShift) + 5) &
          cv::Rect(cv::Point(0, 0), frame.size());
    if (box.empty()) return;
    const cv::Point off(box.x << kShift, box.y << kShift);
    for (auto &p : poly) p -= off;
    cv::Mat m8(box.size(), CV_8UC1, cv::Scalar(0));
    cv::fillPoly(m8, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255), cv::LINE_AA, kShift);
    if (cv::countNonZero(m8) == 0) return;
    if (touched) *touched = touched->empty() ? box : (*touched | box);
    // The inverse similarity, from the box's pixels to the portrait's: p0 = o0 + (q - o) / r.
    const double rn = rx * rx + ry * ry;
    if (!(rn > 0)) return;
    const double ax = rx / rn, ay = -ry / rn;  // 1 / r
    const double tx = box.x - o.x, ty = box.y - o.y;
    const cv::Matx23d inv(ax, -ay, o0.x + ax * tx - ay * ty, ay, ax, o0.y + ay * tx + ax * ty);
    // Each pixel's place on the eye at rest, held between the rest lids (below the lash shadow
    // under the upper one): where a lid opened wider than at rest, the white and the iris go on
    // from the clean part of the eye at rest, column by column, instead of the lid's shadow
    // showing again at its old place.
    const Point u0 = restFps_.at(e.upper), l0 = restFps_.at(e.lower);
    const Point cu = 2.0 * u0 - 0.5 * (o0 + i0), cl = 2.0 * l0 - 0.5 * (o0 + i0);
    auto heightOn = [&](Point c, double t) {  // the rest lid through c at the chord fraction t, below o0
        const Point b = (1 - t) * (1 - t) * o0 + 2 * t * (1 - t) * c + t * t * i0;
        return project(b - o0, down_);
    };
    cv::Mat eye(box.size(), CV_8UC3);
    for (int y = 0; y < box.height; ++y) {
        const uchar *m = m8.ptr<uchar>(y);
        cv::Vec3b *out = eye.ptr<cv::Vec3b>(y);
        for (int x = 0; x < box.width; ++x) {
            if (!m[x]) continue;
            Point p{inv(0, 0) * x + inv(0, 1) * y + inv(0, 2), inv(1, 0) * x + inv(1, 1) * y + inv(1, 2)};
            const double t = std::clamp(((p.x - o0.x) * d0.x + (p.y - o0.y) * d0.y) / n0, 0.0, 1.0);
            const double hi = heightOn(cu, t) + 1.5 * lash, lo2 = heightOn(cl, t);
            const double h = project(p - o0, down_);
            // Bilinear, the border replicated.
            auto sample = [&](Point q, cv::Vec3f &v) {
                const double fx = std::clamp(q.x, 0.0, rest_.cols - 1.0), fy = std::clamp(q.y, 0.0, rest_.rows - 1.0);
                const int x0 = std::max(0, std::min(static_cast<int>(fx), rest_.cols - 2));
                const int y0 = std::max(0, std::min(static_cast<int>(fy), rest_.rows - 2));
                const int x1 = std::min(x0 + 1, rest_.cols - 1), y1 = std::min(y0 + 1, rest_.rows - 1);
                const double wx = fx - x0, wy = fy - y0;
                const cv::Vec3b &a00 = rest_.at<cv::Vec3b>(y0, x0), &a01 = rest_.at<cv::Vec3b>(y0, x1);
                const cv::Vec3b &a10 = rest_.at<cv::Vec3b>(y1, x0), &a11 = rest_.at<cv::Vec3b>(y1, x1);
                for (int ch = 0; ch < 3; ++ch) {
                    v[ch] = static_cast<float>((1 - wy) * ((1 - wx) * a00[ch] + wx * a01[ch]) + wy * ((1 - wx) * a10[ch] + wx * a11[ch]));
                }
            };
            cv::Vec3f v;
            if (!(hi < lo2) || (h >= hi && h <= lo2)) {
                sample(p, v);
            } else {
                // Beyond the eye at rest: the median (by brightness) of five samples down the
                // column's clean part, so a catchlight or a lash is not drawn out into a streak.
                const double from = h < hi ? hi : lo2, step = (h < hi ? 1 : -1) * 0.1 * (lo2 - hi);
                std::array<cv::Vec3f, 5> col;
                for (std::size_t j = 0; j < col.size(); ++j) sample(p + (from - h + step * static_cast<double>(j)) * down_, col[j]);
                std::sort(col.begin(), col.end(), [](const cv::Vec3f &a1, const cv::Vec3f &b1) { return a1[0] + a1[1] + a1[2] < b1[0] + b1[1] + b1[2]; });
                v = col[2];
            }
            for (int ch = 0; ch < 3; ++ch) out[x][ch] = cv::saturate_cast<uchar>(v[ch]);
        }
    }
    cv::Mat roi = frame(box);
    for (int y = 0; y < box.height; ++y) {
        const uchar *m = m8.ptr<uchar>(y), *src = eye.ptr<uchar>(y);
        uchar *px = roi.ptr<uchar>(y);
        for (int x = 0; x < box.width; ++x) {
            if (!m[x]) continue;
            const int a = m[x];
            for (int ch = 0; ch < 3; ++ch) {
                const int v = px[3 * x + ch];
                px[3 * x + ch] = static_cast<uchar>((v * (255 - a) + src[3 * x + ch] * a + 127) / 255);
            }
        }
    }
}

namespace {
// The covered area of `roi` (where `mask` is set) filled from its surroundings, into `lid` (the
// rest of `lid` is `roi`'s own pixels). Telea's fill costs the filled pixels times the radius
// squared: at the full size it was the renderer's largest single cost while an eye closed
// (benchmarks/README.md, change 16). A lid is smooth skin, so a large box is filled at half the
// size and scaled back: a quarter of the pixels, 1.88 -> 0.63 ms for both lids shut (BM_Lids).
// The radius stays the same number of pixels, so it reaches twice as far in the face: halving it
// too (a sixteenth of the work) blurred the lid into something dlib no longer read as a wink
// (tests/cli/wink_follows.py: r 0.68 -> 0.55), the same radius keeps it (0.67). The mask is grown
// at the small size so every covered pixel gets a filled value, and the cover's soft edge
// (draw()) hides the half-size fill's edge.
void fillLid(const cv::Mat &roi, const cv::Mat &mask, double radius, cv::Mat &lid) {
    constexpr int kHalveFrom = 24;  // boxes narrower or lower than this are filled as they are
    if (roi.cols < kHalveFrom || roi.rows < kHalveFrom) {
        cv::inpaint(roi, mask, lid, radius, cv::INPAINT_TELEA);
        return;
    }
    const cv::Size half((roi.cols + 1) / 2, (roi.rows + 1) / 2);
    cv::Mat small, smallMask, smallLid, back;
    cv::resize(roi, small, half, 0, 0, cv::INTER_AREA);
    cv::resize(mask, smallMask, half, 0, 0, cv::INTER_AREA);
    cv::threshold(smallMask, smallMask, 0, 255, cv::THRESH_BINARY);
    cv::inpaint(small, smallMask, smallLid, radius, cv::INPAINT_TELEA);
    cv::resize(smallLid, back, roi.size(), 0, 0, cv::INTER_LINEAR);
    roi.copyTo(lid);
    back.copyTo(lid, mask);
}
// The fill's pixels (where `mask` is set) darker than their floor (kLidFloor of the lit lid's
// luminance times `weight`, 0..1) are moved towards the lit lid's colour until they reach it: the
// fill keeps its shading where it is light, and a shadow it carried down from the orbit takes
// the skin's hue (scaling the shadow up instead kept its red and drew a salmon patch on the Mona
// Lisa; the lid's own colour at rest was grey-mauve on Einstein and s4, lashes and shadow in it).
void liftToLitLid(const cv::Mat &mask, const cv::Mat &weight, const cv::Vec3f &lit, cv::Mat &lid) {
    const float litL = static_cast<float>(luma(lit));
    for (int y = 0; y < lid.rows; ++y) {
        uchar *q = lid.ptr<uchar>(y);
        const uchar *m = mask.ptr<uchar>(y);
        const float *w = weight.ptr<float>(y);
        for (int x = 0; x < lid.cols; ++x) {
            if (!m[x] || w[x] <= 0) continue;
            uchar *p = q + 3 * x;
            const float l = static_cast<float>(luma(cv::Vec3f(p[0], p[1], p[2])));
            const float floorL = kLidFloor * w[x] * litL;
            if (l >= floorL) continue;
            const float a = (floorL - l) / std::max(1.0f, litL - l);
            for (int c = 0; c < 3; ++c) p[c] = cv::saturate_cast<uchar>(p[c] + a * (lit[c] - p[c]));
        }
    }
}
// The lash band along the lid's edge (the quadratic through a, m, b), filled into `mask` (whose
// origin is `off`, in sub-pixel units): `thickest` px at the middle, down to nothing at the ends.
void lashBand(Point a, Point m, Point b, double thickest, Point down, cv::Point off,
              cv::Mat &mask) {
    constexpr int n = 24;
    const double k = 1 << kShift;
    std::vector<cv::Point> band;
    band.reserve(2 * (n + 1));
    // Along the top, then back along the bottom.
    for (const double side : {-kLashAbove, 1 - kLashAbove}) {
        for (int j = 0; j <= n; ++j) {
            const double t = static_cast<double>(side < 0 ? j : n - j) / n;
            const Point q = quadraticAt(a, m, b, t) +
                            side * thickest * std::pow(4 * t * (1 - t), kLashTaper) * down;
            band.emplace_back(cvRound(q.x * k) - off.x, cvRound(q.y * k) - off.y);
        }
    }
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{band}, cv::Scalar(255), cv::LINE_AA,
                 kShift);
}
}  // namespace

double EyeLids::draw(const mpeg4::FeaturePoints &f, cv::Mat &frame, cv::Rect *touched) const {
    double most = 0;
    for (int k = 0; k < 2; ++k) {
        drawEyeball(k, f, frame, touched);
        const double c = closure(f, k);
        if (c <= kStart) continue;
        const double t = std::min(1.0, (c - kStart) / (kFull - kStart));
        const double strength = t * t * (3 - 2 * t);
        most = std::max(most, c);
        const EyeIds &e = kEyes[k];
        const auto ks = static_cast<std::size_t>(k);
        const Point o = f.at(e.outer), i = f.at(e.inner), u = f.at(e.upper), lo = f.at(e.lower);
        // From just under the brow: the orbit's shadow above an open eye goes too, or the dark
        // band over a smooth lid still reads as an open eye.
        const Point crease = u + 0.75 * (browMiddle(f, e) - u);
        // The lid's edge: the moved upper lid, never below the lower one.
        const Point lidEdge = project(lo - u, down_) > 0 ? u : lo;
        // The covered area: the crease down to the lid's edge, corner to corner (the squeezed
        // eye below it stays visible until the lid reaches the lower lid); its top a half-ellipse.
        std::vector<cv::Point> poly;
        bulgeThrough(o, crease, i, kCoverFullness, 24, kShift, poly);
        std::vector<cv::Point> lower;
        quadraticThrough(i, lidEdge, o, 16, kShift, lower);
        poly.insert(poly.end(), lower.begin(), lower.end());
        const int pad = static_cast<int>(std::ceil(0.06 * eyeDistance_)) + 2;
        cv::Rect box = cv::boundingRect(poly);
        box = cv::Rect((box.x >> kShift) - pad, (box.y >> kShift) - pad, (box.width >> kShift) + 2 * pad + 2,
                       (box.height >> kShift) + 2 * pad + 2) & cv::Rect(cv::Point(0, 0), frame.size());
        if (box.empty()) continue;
        if (touched) *touched = touched->empty() ? box : (*touched | box);
        const cv::Point off(box.x << kShift, box.y << kShift);
        for (auto &p : poly) p -= off;
        cv::Mat m8(box.size(), CV_8UC1, cv::Scalar(0));
        cv::fillPoly(m8, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255), cv::LINE_AA, kShift);
        // The lash line along the lid's edge: a thin line corner to corner, and the band over it.
        std::vector<cv::Point> lash;
        quadraticThrough(o, lidEdge, i, 24, kShift, lash);
        for (auto &p : lash) p -= off;
        cv::Mat l8(box.size(), CV_8UC1, cv::Scalar(0));
        const int thick = std::max(1, static_cast<int>(std::lround(0.018 * eyeDistance_)));
        cv::polylines(l8, std::vector<std::vector<cv::Point>>{lash}, false, cv::Scalar(255), thick, cv::LINE_AA, kShift);
        lashBand(o, lidEdge, i, kLashBand * eyeDistance_, down_, off, l8);
        // The lid: the covered area filled from its surroundings (the brow's underside above, the
        // corners, the skin under the lower lid), so the skin runs on smoothly, then the lash line
        // over it. The squeezed eye below the lid is filled as well, though not shown: as a
        // source it bled the iris and the lashes up into the lid, a dark smear that read as a
        // bruise or a squint rather than a closed eye.
        std::vector<cv::Point> eye;
        quadraticThrough(o, u, i, 16, kShift, eye);
        std::vector<cv::Point> below;
        quadraticThrough(i, lo, o, 16, kShift, below);
        eye.insert(eye.end(), below.begin(), below.end());
        for (auto &p : eye) p -= off;
        cv::Mat fill = m8.clone();
        cv::fillPoly(fill, std::vector<std::vector<cv::Point>>{eye}, cv::Scalar(255), cv::LINE_8, kShift);
        const int grow = std::max(1, static_cast<int>(std::lround(0.02 * eyeDistance_)));
        cv::dilate(fill, fill, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * grow + 1, 2 * grow + 1}));
        cv::Mat roi = frame(box), lid;
        fillLid(roi, fill, 0.04 * eyeDistance_ + 2, lid);
        // The floor's weight: whole near the lash line, nothing at the crease (kLidRamp).
        cv::Mat away, weight;
        cv::distanceTransform(l8 < 128, away, cv::DIST_L2, 3);
        const double height = std::max(1.0, project(lidEdge - crease, down_));
        away.convertTo(weight, CV_32F, -1.0 / ((1 - kLidRamp) * height), 1.0 / (1 - kLidRamp));
        cv::min(weight, 1.0, weight);
        liftToLitLid(fill, weight, litLid_[ks], lid);
        cv::Mat cover, lashA;
        m8.convertTo(cover, CV_32F, 1.0 / 255);
        l8.convertTo(lashA, CV_32F, 1.0 / 255);
        const double soft = 0.6 + 0.025 * eyeDistance_;
        cv::GaussianBlur(cover, cover, cv::Size(), soft);
        cv::GaussianBlur(lashA, lashA, cv::Size(), 0.5 + 0.004 * eyeDistance_);
        for (int y = 0; y < box.height; ++y) {
            const float *cv_ = cover.ptr<float>(y), *la = lashA.ptr<float>(y);
            const uchar *li = lid.ptr<uchar>(y);
            uchar *px = roi.ptr<uchar>(y);
            for (int x = 0; x < box.width; ++x) {
                const float a = static_cast<float>(strength) * cv_[x];
                const float b = static_cast<float>(strength) * la[x];
                if (a <= 0 && b <= 0) continue;
                for (int ch = 0; ch < 3; ++ch) {
                    float v = px[3 * x + ch];
                    v += a * (li[3 * x + ch] - v);
                    v += b * (lash_[ks][ch] - v);
                    px[3 * x + ch] = cv::saturate_cast<uchar>(v);
                }
            }
        }
    }
    return most;
}

}  // namespace ftd::synth
