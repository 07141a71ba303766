#include "core/synth/composite_alpha.hpp"

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::synth {

// How far the jaw line is moved towards the face, in feather sigmas (negative: outwards).
constexpr double kJawInset = -1.0;

cv::Mat compositeAlpha(const std::vector<Point> &control, const std::vector<Point> &jaw, cv::Size size, double sigma) {
    const std::size_t n = mpeg4::kFpCount + texture::kForeheadCount + texture::kCheekCount;
    std::vector<cv::Point> pts, hull;
    const Point chin = control[*mpeg4::productIndex({2, 1})];
    const std::size_t jawL = mpeg4::kFpCount + texture::kForeheadCount + 2, jawR = mpeg4::kFpCount + texture::kForeheadCount + 5;
    const int g = sigma > 0 ? static_cast<int>(std::ceil(sigma)) : 0;
    const bool ownJaw = jaw.size() >= 3;
    // Below the jaw-side cheek points the portrait's own jaw takes over from the hull.
    const double jawTop = 0.5 * (control[jawL].y + control[jawR].y);
    Point centre{0, 0};
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) centre = centre + control[i];
    centre = centre / static_cast<double>(mpeg4::kFpCount);
    for (std::size_t i = 0; i < n; ++i) {
        if (ownJaw && (i == jawL || i == jawR || i == *mpeg4::productIndex({2, 1}))) continue;
        pts.emplace_back(cvRound(control[i].x), cvRound(control[i].y));
    }
    if (ownJaw) {
        for (const Point &p : jaw) {
            if (p.y < jawTop) continue;
            const Point d = centre - p;
            const double len = norm(d), in = kJawInset * g;
            const Point q = len > in ? p + (in / len) * d : p;
            pts.emplace_back(cvRound(q.x), cvRound(q.y));
        }
    } else {
        for (std::size_t j : {jawL, jawR}) {
            const Point jp = control[j];
            const Point corner{jp.x, chin.y};
            const Point q = 0.5 * corner + 0.25 * (jp + chin);
            for (int k = 1; k < 8; ++k) {
                const double t = k / 8.0;
                const Point p = (1 - t) * (1 - t) * jp + 2 * t * (1 - t) * q + t * t * chin;
                pts.emplace_back(cvRound(p.x), cvRound(p.y));
            }
        }
    }
    cv::convexHull(pts, hull);
    cv::Mat a(size, CV_8UC1, cv::Scalar(0));
    cv::fillConvexPoly(a, hull, cv::Scalar(255), cv::LINE_AA);
    if (sigma > 0) {
        cv::dilate(a, a, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * g + 1, 2 * g + 1)));
        cv::GaussianBlur(a, a, cv::Size(), sigma);
    }
    return a;
}

}  // namespace ftd::synth
