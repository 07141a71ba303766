#pragma once
// A small FTD model trained by the real pipeline on synthetic frames: a textured face whose
// brow region darkens as FAP 31 (raise_l_i_eyebrow) rises. Fast (well under a second), so the
// model-file tests can run under the sanitizers.

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/ftd/trainer.hpp"
#include "core/mpeg4/fapu.hpp"
#include "tests/support/synthetic_face.hpp"

namespace ftd::test {

inline texture::TrainerOptions smallTrainerOptions() {
    texture::TrainerOptions o;
    o.layout.size = cv::Size(64, 80);
    o.featherSigma = 1.0;
    o.pca.fixedComponents = 4;
    o.regressor.searchSeconds = 0.5;
    o.regressor.searchMaxSamples = 40;
    return o;
}

inline texture::AlignedSet syntheticAlignedSet(int frames = 40) {
    cv::Mat base(400, 400, CV_8UC3);
    cv::randu(base, cv::Scalar::all(60), cv::Scalar::all(200));
    cv::GaussianBlur(base, base, cv::Size(), 2.0);
    texture::TrainingFrame neutral{base, syntheticNeutralFace(), 0};
    const auto fapus = *mpeg4::measureFapus(neutral.fps);
    std::vector<texture::TrainingFrame> all{neutral};
    for (int i = 1; i < frames; ++i) {
        mpeg4::FapVector f{};
        const double t = std::sin(0.3 * i);
        f[9] = 200 * t;  // FAP 31
        cv::Mat img = base.clone();
        // Darker forehead with the raised brow: a texture change the FAPs explain.
        cv::Mat roi = img(cv::Rect(120, 100, 160, 70));
        roi.convertTo(roi, -1, 1.0 - 0.3 * std::max(0.0, t));
        all.push_back({img, mpeg4::applyFaps(neutral.fps, fapus, f), i});
    }
    return *texture::alignFrames(neutral, all, smallTrainerOptions());
}

inline texture::FtdModel syntheticModel() {
    auto set = syntheticAlignedSet();
    auto m = texture::trainModel(set, {}, smallTrainerOptions());
    m->metadataJson = R"({"tool":"test"})";
    return std::move(*m);
}

}  // namespace ftd::test
