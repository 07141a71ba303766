#include "core/synth/skin.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace ftd::synth {

namespace {
cv::Mat quadMask(const cv::Mat &image, const mpeg4::FeaturePoints &fps) {
    cv::Mat mask(image.size(), CV_8UC1, cv::Scalar(0));
    cv::fillConvexPoly(mask, skinQuad(fps), cv::Scalar(255));
    return mask;
}
}  // namespace

std::vector<cv::Point> skinQuad(const mpeg4::FeaturePoints &fps) {
    std::vector<cv::Point> quad;
    for (auto id : {mpeg4::FeaturePointId{3, 7}, {3, 8}, {8, 4}, {8, 3}}) {
        quad.emplace_back(cvRound(fps.at(id).x), cvRound(fps.at(id).y));
    }
    return quad;
}

cv::Scalar meanSkinColour(const cv::Mat &image, const mpeg4::FeaturePoints &fps,
                          const cv::Scalar &fallback) {
    const cv::Mat mask = quadMask(image, fps);
    return cv::countNonZero(mask) > 0 ? cv::mean(image, mask) : fallback;
}

cv::Vec3f skinShading(const cv::Mat &image, const mpeg4::FeaturePoints &fps) {
    const cv::Vec3f none(1, 1, 1);
    if (image.empty() || image.type() != CV_8UC3) return none;
    const cv::Mat mask = quadMask(image, fps);
    // Least squares of log(channel) on log(luminance), by sums.
    double n = 0, sx = 0, sxx = 0, sy[3] = {0, 0, 0}, sxy[3] = {0, 0, 0}, mean[3] = {0, 0, 0};
    for (int y = 0; y < image.rows; ++y) {
        const uchar *m = mask.ptr<uchar>(y);
        const cv::Vec3b *p = image.ptr<cv::Vec3b>(y);
        for (int x = 0; x < image.cols; ++x) {
            if (!m[x]) continue;
            const cv::Vec3b b = p[x];
            const double lum = luma(b);
            if (lum < 20 || std::max({b[0], b[1], b[2]}) > 250) continue;  // noise, clipped
            const double lx = std::log(lum);
            n += 1, sx += lx, sxx += lx * lx;
            for (int c = 0; c < 3; ++c) {
                const double ly = std::log(std::max(1.0, static_cast<double>(b[c])));
                sy[c] += ly, sxy[c] += lx * ly, mean[c] += b[c];
            }
        }
    }
    if (n < 50) return none;
    const double vx = sxx / n - (sx / n) * (sx / n);
    if (!(vx > 1e-4)) return none;  // an even patch says nothing of its shadows
    cv::Vec3d w, m;
    for (int c = 0; c < 3; ++c) {
        w[c] = std::clamp((sxy[c] / n - (sx / n) * (sy[c] / n)) / vx, 0.5, 2.0);
        m[c] = mean[c] / n;
    }
    // Each channel's share of the luminance weighs its slope: sum_c share_c w_c = 1.
    const double norm = luma(m.mul(w)) / luma(m);
    return {static_cast<float>(w[0] / norm), static_cast<float>(w[1] / norm),
            static_cast<float>(w[2] / norm)};
}

}  // namespace ftd::synth
