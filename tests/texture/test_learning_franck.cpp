// The learning unit on the real franck.mp4 clip with the real dlib model (label "data").
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>

#include "core/ftd/model.hpp"
#include "core/ftd/trainer.hpp"
#include "tools/common/performer_clip.hpp"

using namespace ftd;
using namespace ftd::texture;

namespace {

struct Franck {
    tools::PerformerClip clip;
    AlignedSet set;
};

const Franck &franck() {
    static const Franck f = [] {
        auto lm = tools::openLandmarker(FTD_DLIB_LANDMARKS);
        EXPECT_TRUE(lm.ok());
        tools::ClipOptions o;
        o.maxFrames = 300;
        o.progress = false;
        auto clip = tools::loadPerformerClip(std::string(FTD_DATA_DIR) + "/franck.mp4", o, &*lm);
        EXPECT_TRUE(clip.ok()) << clip.error().message;
        auto set = alignFrames(clip->neutral, clip->frames, TrainerOptions{});
        EXPECT_TRUE(set.ok());
        return Franck{std::move(*clip), std::move(*set)};
    }();
    return f;
}

}  // namespace

// One test for the clip (decoding and 300 dlib fits cost most of it), checked in steps.
TEST(LearningFranck, HeldOutBlockIsPredictedAndBeatsGeometryOnly) {
    const auto &f = franck();
    EXPECT_EQ(f.clip.noFace, 0);
    EXPECT_EQ(f.set.crops.size(), 300u);
    // Frame 0 smiles (FINDINGS.md pitfall 1): a warning, and another neutral.
    ASSERT_FALSE(f.clip.warnings.empty());
    EXPECT_NE(f.clip.warnings[0].find("smiling"), std::string::npos) << f.clip.warnings[0];
    EXPECT_NE(f.clip.neutral.index, 0);

    const int n = static_cast<int>(f.set.crops.size());
    std::vector<int> train, test;
    for (int i = 0; i < n; ++i) (i < n * 4 / 5 ? train : test).push_back(i);  // the last fifth held out
    TrainerOptions o;
    o.pca.fixedComponents = 30;
    o.regressor.searchSeconds = 5;
    TrainReport report;
    auto model = trainModel(f.set, train, o, &report);
    ASSERT_TRUE(model.ok()) << model.error().message;
    EXPECT_EQ(model->pca.components(), 30);

    const EriLayout &layout = model->eriLayout();
    const Eigen::MatrixXf xs = eriMatrix(f.set, layout, test);
    const Eigen::MatrixXd truth = ((xs.rowwise() - model->pca.mean.transpose()) * model->pca.basis).cast<double>();
    Eigen::MatrixXd fs(static_cast<Eigen::Index>(test.size()), 31);
    for (std::size_t i = 0; i < test.size(); ++i) fs.row(static_cast<Eigen::Index>(i)) = f.set.faps.row(test[i]);
    const Eigen::MatrixXd pred = model->regressor.predict(fs);
    const auto s = scoreColumns(truth.leftCols(5), pred.leftCols(5));
    // Measured 0.90 (SCC, first five components, nu-RBF, this split); the floor leaves margin
    // for libsvm's and dlib's numerics on another machine.
    EXPECT_GT(s.meanScc(), 0.6);
    std::cout << "SCC first five " << s.meanScc() << "\n";

    double psnrGeo = 0, psnrFtd = 0;
    for (std::size_t i = 0; i < test.size(); ++i) {
        const auto r = static_cast<std::size_t>(test[i]);
        mpeg4::FapVector v;
        for (int k = 0; k < 31; ++k) v[static_cast<std::size_t>(k)] = f.set.faps(test[i], k);
        const cv::Mat ftd = applyRatio(model->neutralCrop, model->predictRatio(v));
        ASSERT_TRUE(cv::checkRange(model->predictRatio(v)));
        psnrGeo += maskedPsnr(f.set.crops[r], model->neutralCrop, model->mask);
        psnrFtd += maskedPsnr(f.set.crops[r], ftd, model->mask);
    }
    psnrGeo /= double(test.size());
    psnrFtd /= double(test.size());
    // Measured: geometry-only 28.6 dB, FTD 32.5 dB.
    std::cout << "PSNR geometry " << psnrGeo << " FTD " << psnrFtd << "\n";
    EXPECT_GT(psnrFtd, psnrGeo + 2.0) << "geometry " << psnrGeo << " FTD " << psnrFtd;
}

TEST(LearningFranck, TheFixtureModelFileLoads) {
    std::ifstream in(FTD_TEST_MODEL, std::ios::binary);
    ASSERT_TRUE(in) << FTD_TEST_MODEL;
    auto m = readModel(in, FTD_TEST_MODEL);
    ASSERT_TRUE(m.ok()) << m.error().message;
    EXPECT_EQ(m->layout.size, cv::Size(200, 240));
    EXPECT_GE(m->pca.components(), 20);
    EXPECT_NE(m->metadataJson.find("franck.mp4"), std::string::npos);
    const cv::Mat r = m->predictRatio(mpeg4::FapVector{});
    EXPECT_TRUE(cv::checkRange(r, true, nullptr, 0.2, 5.0));
}
