#pragma once
// A small FtdModel and a textured portrait built without any data, for the synthesis unit tests:
// the synthetic neutral face's geometry in the model crop, a smooth three-component eigenERI
// basis, and a ridge bank that maps FAPs linearly to coefficients (zero FAPs to exactly zero:
// the training FAPs come in +/- pairs), so the ratio at zero FAPs is exactly the mean, 1.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/ftd/model.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/target.hpp"
#include "tests/support/synthetic_face.hpp"

namespace ftd::test {

// A portrait with texture everywhere (so that misplaced pixels show), the synthetic face at
// `offset` in it.
inline cv::Mat syntheticPortrait(cv::Size size = {420, 480}, Point offset = {10, 20}, unsigned seed = 3) {
    cv::Mat noise(size, CV_32FC3);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(-1), cv::Scalar::all(1));
    cv::GaussianBlur(noise, noise, cv::Size(), 1.5);
    cv::Mat img(size, CV_32FC3);
    const mpeg4::FeaturePoints f = syntheticNeutralFace();
    const Point centre = f.at(9, 15) + offset;
    for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < size.width; ++x) {
            const double dx = (x - centre.x) / 110.0, dy = (y - centre.y + 30) / 150.0;
            const bool face = dx * dx + dy * dy < 1;
            const cv::Vec3f base = face ? cv::Vec3f(110, 140, 190) : cv::Vec3f(60 + 0.2f * x, 90, 70 + 0.1f * y);
            img.at<cv::Vec3f>(y, x) = base + 25.0f * noise.at<cv::Vec3f>(y, x);
        }
    }
    // Dark features where the FPs are: eyes, brows, lips.
    cv::Mat out;
    img.convertTo(out, CV_8UC3);
    for (auto id : {mpeg4::FeaturePointId{3, 5}, {3, 6}}) {
        cv::circle(out, cv::Point(cvRound(f.at(id).x + offset.x), cvRound(f.at(id).y + offset.y)), 5, cv::Scalar(40, 30, 30), -1, cv::LINE_AA);
    }
    for (auto [a, b] : {std::pair{mpeg4::FeaturePointId{4, 1}, mpeg4::FeaturePointId{4, 5}}, {{4, 2}, {4, 6}}, {{8, 3}, {8, 4}}}) {
        cv::line(out, cv::Point(cvRound(f.at(a).x + offset.x), cvRound(f.at(a).y + offset.y)),
                 cv::Point(cvRound(f.at(b).x + offset.x), cvRound(f.at(b).y + offset.y)), cv::Scalar(50, 50, 90), 3, cv::LINE_AA);
    }
    return out;
}

inline mpeg4::FeaturePoints syntheticPortraitFps(Point offset = {10, 20}) {
    mpeg4::FeaturePoints f = syntheticNeutralFace();
    for (auto &p : f.points()) p += offset;
    return f;
}

// The synthetic portrait enrolled as a target (a test failure and abort when it cannot be).
inline synth::TargetFace syntheticPortraitTarget() {
    auto t = synth::enrolTarget(syntheticPortrait(), syntheticPortraitFps());
    if (!t) {
        ADD_FAILURE() << t.error().message;
        std::abort();
    }
    return *t;
}

inline std::shared_ptr<const texture::FtdModel> syntheticLinearModel(bool colour = true) {
    auto m = std::make_shared<texture::FtdModel>();
    const mpeg4::FeaturePoints face = syntheticNeutralFace();
    const mpeg4::Similarity toCrop = texture::cropTransform(face, m->layout);
    for (const Point &p : texture::neutralControlPoints(face)) m->neutralControl.push_back(toCrop.apply(p));
    m->triangles = *geometry::delaunay(m->neutralControl);
    m->mask = texture::faceMask(m->neutralControl, m->layout.size, 3.0);
    m->eri.colour = colour;
    // The performer's neutral: a skin colour with a gentle shading, darker "brows".
    cv::Mat crop(m->layout.size, CV_8UC3);
    for (int y = 0; y < crop.rows; ++y) {
        for (int x = 0; x < crop.cols; ++x) crop.at<cv::Vec3b>(y, x) = cv::Vec3b(120, 150, static_cast<uchar>(170 + y / 12));
    }
    m->neutralCrop = crop;
    m->finalise();
    const int d = m->eriLayout().dims();
    constexpr int k = 3;
    // Smooth patterns, orthonormalised: the eigenERIs.
    Eigen::MatrixXf raw(d, k);
    for (int i = 0; i < d; ++i) {
        for (int j = 0; j < k; ++j) raw(i, j) = static_cast<float>(std::sin(0.002 * (j + 1) * i + j));
    }
    Eigen::HouseholderQR<Eigen::MatrixXf> qr(raw);
    m->pca.basis = qr.householderQ() * Eigen::MatrixXf::Identity(d, k);
    m->pca.mean = Eigen::VectorXf::Ones(d);
    m->pca.eigenvalues = Eigen::VectorXd::Constant(k, 1.0);
    m->pca.totalVariance = k;
    m->pca.cumulativeShare = {1.0 / 3, 2.0 / 3, 1.0};
    // FAPs -> coefficients: linear, a FAP of 100 units moves a coefficient by about 2 (ratios of
    // a few percent over the face), trained on +/- pairs so the bias is exactly zero.
    std::mt19937 rng(11);
    std::normal_distribution<double> n01(0, 1);
    Eigen::MatrixXd a(static_cast<Eigen::Index>(mpeg4::kProductFapCount), k);
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
        for (Eigen::Index j = 0; j < k; ++j) a(i, j) = 0.02 * n01(rng);
    }
    constexpr int pairs = 40;
    Eigen::MatrixXd x(2 * pairs, a.rows());
    for (int i = 0; i < pairs; ++i) {
        for (Eigen::Index j = 0; j < a.rows(); ++j) {
            const double v = 150 * n01(rng);
            x(2 * i, j) = v;
            x(2 * i + 1, j) = -v;
        }
    }
    m->regressor = *texture::FapRegressor::trainWith(x, x * a, texture::RegressorKind::Ridge, 0, 0, 0, 1e-6);
    m->metadataJson = "{\"synthetic\":true}";
    return m;
}

}  // namespace ftd::test
