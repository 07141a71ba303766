#include "core/ftd/face_geometry.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace ftd::texture {

namespace {

using mpeg4::FeaturePoints;

// A head-aligned frame: origin at the mid-point of the eye corners, x along the eye line to the
// image's right, unit = the outer-corner distance, y perpendicular (image-down).
struct HeadFrame {
    Point origin, ex, ey;
    double unit = 1;
    Point toImage(double x, double y) const { return origin + (x * unit) * ex + (y * unit) * ey; }
};

HeadFrame headFrame(const FeaturePoints &f) {
    HeadFrame h;
    const Point l = f.at(3, 7), r = f.at(3, 8);  // outer corners: face's left is image right
    h.origin = 0.5 * (l + r);
    const Point d = l - r;
    h.unit = norm(d);
    h.ex = d / h.unit;
    h.ey = {-h.ex.y, h.ex.x};
    return h;
}

double along(const HeadFrame &h, Point p) {  // y coordinate in head units
    const Point d = p - h.origin;
    return (d.x * h.ey.x + d.y * h.ey.y) / h.unit;
}

}  // namespace

double controlEyeDistance(const std::vector<Point> &control) {
    return distance(control[*mpeg4::productIndex({3, 5})], control[*mpeg4::productIndex({3, 6})]);
}

std::vector<Point> neutralControlPoints(const FeaturePoints &n) {
    std::vector<Point> out(n.points().begin(), n.points().end());
    const HeadFrame h = headFrame(n);
    // Heights (head units, y down): brows, nose bottom, mouth, chin.
    const double brow = std::min({along(h, n.at(4, 3)), along(h, n.at(4, 4)),
                                  along(h, n.at(4, 1)), along(h, n.at(4, 2))});
    const double nose = along(h, n.at(9, 15));
    const double eyeNose = nose - 0.5 * (along(h, n.at(3, 5)) + along(h, n.at(3, 6)));
    const double mouth = along(h, n.at(8, 3)) * 0.5 + along(h, n.at(8, 4)) * 0.5;
    const double chin = along(h, n.at(2, 1));
    // Forehead: two rows above the brows, rigid with the head.
    for (double up : {0.55, 0.9}) {
        for (double x : {-0.55, -0.28, 0.0, 0.28, 0.55}) {
            out.push_back(h.toImage(x, brow - up * eyeNose));
        }
    }
    // Cheeks: temples, cheekbones, jaw sides at mouth height.
    for (double side : {-1.0, 1.0}) {
        out.push_back(h.toImage(side * 0.62, 0.0));
        out.push_back(h.toImage(side * 0.60, nose));
        out.push_back(h.toImage(side * 0.52, mouth + 0.1));
    }
    // Anchors well outside the face so that no face triangle touches the crop's edge.
    const double half = 1.35;  // beyond the crop edge at the default layout
    const double top = brow - 1.8 * eyeNose, bottom = 1.8 * chin;
    for (double x : {-half, 0.0, half}) {
        out.push_back(h.toImage(x, top));
        out.push_back(h.toImage(x, bottom));
    }
    out.push_back(h.toImage(-half, 0.5 * (top + bottom)));
    out.push_back(h.toImage(half, 0.5 * (top + bottom)));
    return out;
}

Result<std::vector<Point>> frameControlPoints(const FeaturePoints &frame,
                                              const FeaturePoints &neutral,
                                              const std::vector<Point> &neutralControl) {
    auto pose = mpeg4::fitPose(frame, neutral);
    if (!pose) return pose.error();
    const mpeg4::Similarity back = pose->inverse();
    std::vector<Point> out(frame.points().begin(), frame.points().end());
    for (std::size_t i = mpeg4::kFpCount; i < neutralControl.size(); ++i) {
        out.push_back(back.apply(neutralControl[i]));
    }
    return out;
}

mpeg4::Similarity cropTransform(const FeaturePoints &n, const CropLayout &layout) {
    const Point l = n.at(3, 5), r = n.at(3, 6);
    const Point mid = 0.5 * (l + r), d = l - r;
    mpeg4::Similarity s;
    s.theta = -std::atan2(d.y, d.x);
    s.scale = layout.eyeSpacing * layout.size.width / norm(d);
    const Point target{layout.eyeCentreX * layout.size.width, layout.eyeCentreY * layout.size.height};
    mpeg4::Similarity noShift = s;
    s.translation = target - noShift.apply(mid);
    return s;
}

namespace {
std::vector<cv::Point> toCv(const std::vector<Point> &pts) {
    std::vector<cv::Point> out;
    for (const Point &p : pts) out.emplace_back(cvRound(p.x), cvRound(p.y));
    return out;
}
std::vector<Point> pick(const std::vector<Point> &c, std::initializer_list<mpeg4::FeaturePointId> ids) {
    std::vector<Point> out;
    for (auto id : ids) out.push_back(c[*mpeg4::productIndex(id)]);
    return out;
}
void fillHull(cv::Mat &m, const std::vector<Point> &pts, int value) {
    std::vector<cv::Point> hull;
    cv::convexHull(toCv(pts), hull);
    cv::fillConvexPoly(m, hull, cv::Scalar(value), cv::LINE_AA);
}
// The mask's outline: FPs, forehead, and the cheek points pulled a fifth of the way towards the
// nose, so that a turning head does not bring hair or background into the ratio (seen on d3 as
// dark streaks along the jaw).
std::vector<Point> faceHullPoints(const std::vector<Point> &c) {
    std::vector<Point> out(c.begin(), c.begin() + mpeg4::kFpCount + kForeheadCount);
    const Point centre = c[*mpeg4::productIndex({9, 15})];
    for (std::size_t i = 0; i < kCheekCount; ++i) {
        const Point p = c[mpeg4::kFpCount + kForeheadCount + i];
        out.push_back(centre + 0.8 * (p - centre));
    }
    return out;
}
}  // namespace

cv::Mat faceMask(const std::vector<Point> &c, cv::Size size, double featherSigma) {
    cv::Mat m(size, CV_8UC1, cv::Scalar(0));
    fillHull(m, faceHullPoints(c), 255);
    const double es = distance(c[*mpeg4::productIndex({3, 5})], c[*mpeg4::productIndex({3, 6})]);
    const int grow = std::max(1, static_cast<int>(std::lround(0.05 * es)));
    cv::Mat holes(size, CV_8UC1, cv::Scalar(0));
    using Id = mpeg4::FeaturePointId;
    const std::vector<Point> leftEye = pick(c, {Id{3, 7}, Id{3, 1}, Id{3, 11}, Id{3, 3}});
    const std::vector<Point> rightEye = pick(c, {Id{3, 8}, Id{3, 2}, Id{3, 12}, Id{3, 4}});
    const std::vector<Point> mouth = pick(c, {Id{8, 3}, Id{2, 2}, Id{8, 4}, Id{2, 3}});
    for (const auto *poly : {&leftEye, &rightEye, &mouth}) {
        const auto p = toCv(*poly);
        cv::fillPoly(holes, std::vector<std::vector<cv::Point>>{p}, cv::Scalar(255), cv::LINE_AA);
    }
    cv::dilate(holes, holes,
               cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * grow + 1, 2 * grow + 1)));
    m.setTo(0, holes);
    cv::Mat f;
    m.convertTo(f, CV_32F, 1.0 / 255);
    if (featherSigma > 0) {
        // Erode first so the feathered edge stays inside the hull and outside the holes.
        const int e = static_cast<int>(std::ceil(featherSigma));
        cv::Mat er;
        cv::erode(m, er, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * e + 1, 2 * e + 1)));
        er.convertTo(f, CV_32F, 1.0 / 255);
        cv::GaussianBlur(f, f, cv::Size(), featherSigma);
        f.setTo(0, m == 0);
    }
    return f;
}

cv::Mat browRegion(const std::vector<Point> &c, cv::Size size) {
    cv::Mat m(size, CV_8UC1, cv::Scalar(0));
    using Id = mpeg4::FeaturePointId;
    std::vector<Point> pts = pick(c, {Id{4, 1}, Id{4, 2}, Id{4, 3}, Id{4, 4}, Id{4, 5}, Id{4, 6},
                                      Id{3, 1}, Id{3, 2}, Id{3, 11}, Id{3, 12}});
    for (std::size_t i = 0; i < kForeheadCount; ++i) pts.push_back(c[mpeg4::kFpCount + i]);
    fillHull(m, pts, 255);
    return m;
}

cv::Mat cheekRegion(const std::vector<Point> &c, cv::Size size) {
    cv::Mat m(size, CV_8UC1, cv::Scalar(0));
    using Id = mpeg4::FeaturePointId;
    const std::size_t k = mpeg4::kFpCount + kForeheadCount;
    // Per side: under the eye, beside the nose, the mouth corner and the cheek points.
    std::vector<Point> right = pick(c, {Id{3, 4}, Id{3, 8}, Id{9, 2}, Id{8, 4}});
    right.push_back(c[k + 1]);
    right.push_back(c[k + 2]);
    std::vector<Point> left = pick(c, {Id{3, 3}, Id{3, 7}, Id{9, 1}, Id{8, 3}});
    left.push_back(c[k + 4]);
    left.push_back(c[k + 5]);
    fillHull(m, right, 255);
    fillHull(m, left, 255);
    return m;
}

}  // namespace ftd::texture
