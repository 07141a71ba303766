// The texture report's arithmetic on images made by hand: regions where the FPs say, texture as
// the mean grey-level difference, expressive and calm fifths, the applied ratio.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "tests/support/synthetic_portrait.hpp"
#include "tools/common/texture_report.hpp"

using namespace ftd;

namespace {

double eyeDistance(const mpeg4::FeaturePoints &f) {
    const Point a = f.at({3, 5}), b = f.at({3, 6});
    return std::hypot(a.x - b.x, a.y - b.y);
}

TEST(TextureReport, RegionsLieWhereTheirFeaturesAre) {
    const mpeg4::FeaturePoints f = test::syntheticPortraitFps();
    const double d = eyeDistance(f);
    const auto regions = tools::faceRegions(f, d, {420, 480});
    ASSERT_EQ(regions.size(), 7u);
    EXPECT_EQ(regions[0].first, "face");
    auto has = [&](const std::string &name, Point p) {
        for (const auto &[n, m] : regions) {
            if (n == name) return m.at<uchar>(static_cast<int>(p.y), static_cast<int>(p.x)) > 0;
        }
        ADD_FAILURE() << "no region " << name;
        return false;
    };
    const Point browL = f.at({4, 1}), browR = f.at({4, 2}), pupil = f.at({3, 5}), chin = f.at({2, 1});
    const Point lips = (f.at({8, 1}) + f.at({8, 2})) * 0.5;
    EXPECT_TRUE(has("forehead", {0.5 * (browL.x + browR.x), std::min(browL.y, browR.y) - 0.4 * d}));
    EXPECT_FALSE(has("forehead", pupil));
    EXPECT_TRUE(has("eyes", pupil));
    EXPECT_TRUE(has("glabella", {0.5 * (browL.x + browR.x), 0.5 * (browL.y + browR.y)}));
    EXPECT_TRUE(has("mouth", lips));
    EXPECT_FALSE(has("chin", lips));
    EXPECT_TRUE(has("chin", {chin.x, chin.y - 0.15 * d}));
    for (const Point p : {pupil, lips, chin}) EXPECT_TRUE(has("face", p));
    EXPECT_FALSE(has("face", {2, 2}));
}

TEST(TextureReport, TextureIsTheMeanDifferenceAndFollowsTheExpression) {
    const mpeg4::FeaturePoints f = test::syntheticPortraitFps();
    const auto regions = tools::faceRegions(f, eyeDistance(f), {420, 480});
    const cv::Mat &forehead = regions[1].second;
    tools::TextureRecorder rec(regions);
    const cv::Mat geometry(480, 420, CV_8UC3, cv::Scalar(100, 100, 100));
    // Ten frames: expression i; the FTD frame is brighter by 2*i grey levels on the forehead.
    for (int i = 0; i < 10; ++i) {
        cv::Mat ftd = geometry.clone();
        ftd.setTo(cv::Scalar::all(100 + 2 * i), forehead);
        rec.add(ftd, geometry, i);
    }
    const auto s = rec.summary();
    // The expressive fifth is frames 8 and 9 (16, 18 grey levels), the calm fifth 0 and 1 (0, 2).
    EXPECT_NEAR(s["forehead"]["texture_expressive"].get<double>(), 17.0, 1e-9);
    EXPECT_NEAR(s["forehead"]["texture_calm"].get<double>(), 1.0, 1e-9);
    EXPECT_NEAR(s["forehead"]["expressive_over_calm"].get<double>(), 17.0, 1e-9);
    EXPECT_NEAR(s["eyes"]["texture_expressive"].get<double>(), 0.0, 1e-9);
    EXPECT_TRUE(s["eyes"]["expressive_over_calm"].is_null());
    // The applied ratio on the forehead spans 100/100 .. 118/100.
    EXPECT_NEAR(s["forehead"]["ratio_p05"].get<double>(), 1.0, 0.021);
    EXPECT_NEAR(s["forehead"]["ratio_p95"].get<double>(), 1.18, 0.021);
    // The whole face's texture is the forehead's diluted by its share of the face.
    const double share = cv::countNonZero(forehead & regions[0].second) / static_cast<double>(cv::countNonZero(regions[0].second));
    EXPECT_NEAR(s["face"]["texture_expressive"].get<double>(), 17.0 * share, 0.01);
}

}  // namespace
