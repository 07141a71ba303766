// The portrait's skin (core/synth/skin.hpp): its shading law on hand-made images, and the
// synthesizer darkening a fold in the portrait's own hue (label "unit").
#include <cmath>

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/synth/skin.hpp"
#include "core/synth/synthesizer.hpp"
#include "core/synth/target.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;

namespace {

constexpr double kLuma[3] = {0.114, 0.587, 0.299};

// A portrait-sized image lit by a gradient t in [0.45, 0.95] (left to right and top to bottom),
// channel c = 255 a_c t^p_c: skin whose shadows deepen each channel by its own power.
cv::Mat shadedSkin(cv::Vec3d a, cv::Vec3d p, cv::Size size = {420, 480}) {
    cv::Mat img(size, CV_8UC3);
    for (int y = 0; y < size.height; ++y) {
        for (int x = 0; x < size.width; ++x) {
            const double t = 0.45 + 0.25 * x / (size.width - 1) + 0.25 * y / (size.height - 1);
            for (int c = 0; c < 3; ++c)
                img.at<cv::Vec3b>(y, x)[c] =
                    cv::saturate_cast<uchar>(255 * a[c] * std::pow(t, p[c]));
        }
    }
    return img;
}

// sum_c share_c w_c over the skin quad: 1 when the luminance's change is kept.
double luminanceShare(const cv::Mat &img, const mpeg4::FeaturePoints &fps, const cv::Vec3f &w) {
    const cv::Scalar m = synth::meanSkinColour(img, fps, cv::Scalar::all(0));
    const double lum = kLuma[0] * m[0] + kLuma[1] * m[1] + kLuma[2] * m[2];
    return (kLuma[0] * m[0] * w[0] + kLuma[1] * m[1] * w[1] + kLuma[2] * m[2] * w[2]) / lum;
}

}  // namespace

// Each channel's log against the luminance's log: with channel c = a_c t^p_c the slopes are in
// the proportions of the powers, scaled so the luminance's change is kept.
TEST(SkinShading, ReadsEachChannelsDeepeningInTheShadows) {
    const mpeg4::FeaturePoints fps = test::syntheticPortraitFps();
    const cv::Mat img = shadedSkin({0.55, 0.7, 0.9}, {1.6, 1.1, 0.8});
    const cv::Vec3f w = synth::skinShading(img, fps);
    EXPECT_NEAR(w[0] / w[2], 2.0, 0.04) << w;
    EXPECT_NEAR(w[1] / w[2], 1.375, 0.03) << w;
    EXPECT_NEAR(luminanceShare(img, fps, w), 1.0, 1e-3) << w;
    EXPECT_GT(w[0], 1.2f);  // blue darkens faster than the luminance, red slower
    EXPECT_LT(w[2], 0.9f);
}

// Grey skin darkens grey; an even patch, or one with too few usable pixels, says nothing.
TEST(SkinShading, GreyEvenOrClippedSkinDarkensAllChannelsAlike) {
    const mpeg4::FeaturePoints fps = test::syntheticPortraitFps();
    const cv::Vec3f grey = synth::skinShading(shadedSkin({0.8, 0.8, 0.8}, {1, 1, 1}), fps);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(grey[c], 1.0f, 0.01f) << grey;
    const cv::Mat even(480, 420, CV_8UC3, cv::Scalar(110, 140, 190));
    EXPECT_EQ(synth::skinShading(even, fps), cv::Vec3f(1, 1, 1));
    const cv::Mat clipped(480, 420, CV_8UC3, cv::Scalar(120, 200, 255));
    EXPECT_EQ(synth::skinShading(clipped, fps), cv::Vec3f(1, 1, 1));
    EXPECT_EQ(synth::skinShading(cv::Mat(), fps), cv::Vec3f(1, 1, 1));
}

// Where the texture darkens a warm portrait, blue falls faster than red, as its own shadows do,
// and the luminance falls as far as with the three channels alike; where it brightens, nothing
// changes. With SynthOptions::portraitShading off all three fall by one factor.
TEST(Synthesizer, AFoldDeepensThePortraitsSkinInItsOwnHue) {
    const mpeg4::FeaturePoints fps = test::syntheticPortraitFps();
    auto target = synth::enrolTarget(shadedSkin({0.55, 0.7, 0.9}, {1.6, 1.1, 0.8}), fps);
    ASSERT_TRUE(target.ok()) << target.error().message;
    const cv::Vec3f w = synth::skinShading(target->image, target->fps);
    const auto model = test::syntheticLinearModel(false);  // a luminance ratio
    synth::SynthOptions grey, geometry;
    grey.portraitShading = false;
    geometry.method = synth::Method::Geometry;
    auto own = synth::Synthesizer::create(model, *target);
    auto alike = synth::Synthesizer::create(model, *target, grey);
    auto warp = synth::Synthesizer::create(model, *target, geometry);
    ASSERT_TRUE(own.ok() && alike.ok() && warp.ok());
    mpeg4::FapVector faps{};
    faps[*mpeg4::productFapIndex(3)] = 300;   // the jaw, the brows and the mouth's corners: a
    faps[*mpeg4::productFapIndex(31)] = 200;  // ratio of a few percent over the face
    faps[*mpeg4::productFapIndex(53)] = 150;
    const cv::Mat a = own->render(faps)->clone(), b = alike->render(faps)->clone(),
                  g = warp->render(faps)->clone();
    int darker = 0, brighter = 0;
    double relB = 0, relR = 0, relBAlike = 0, relRAlike = 0, lumOwn = 0, lumAlike = 0;
    for (int y = 0; y < g.rows; ++y) {
        for (int x = 0; x < g.cols; ++x) {
            const cv::Vec3b p = g.at<cv::Vec3b>(y, x), q = a.at<cv::Vec3b>(y, x),
                            r = b.at<cv::Vec3b>(y, x);
            const double lg = kLuma[0] * p[0] + kLuma[1] * p[1] + kLuma[2] * p[2];
            const double lb = kLuma[0] * r[0] + kLuma[1] * r[1] + kLuma[2] * r[2];
            if (lb < lg - 4) {  // darkened by the ratio by at least 4 grey levels
                ++darker;
                relB += 1 - q[0] / double(p[0]), relR += 1 - q[2] / double(p[2]);
                relBAlike += 1 - r[0] / double(p[0]), relRAlike += 1 - r[2] / double(p[2]);
                lumOwn += lg - (kLuma[0] * q[0] + kLuma[1] * q[1] + kLuma[2] * q[2]);
                lumAlike += lg - lb;
            } else if (lb > lg + 1) {
                ++brighter;
                EXPECT_EQ(q, r) << "brightened at (" << x << "," << y << ")";
            }
        }
    }
    ASSERT_GT(darker, 200) << "the ratio darkens too little of the face to tell";
    ASSERT_GT(brighter, 0);
    // Blue's relative drop over red's: the shading law's ratio with it, 1 without.
    EXPECT_NEAR(relB / relR, w[0] / w[2], 0.25) << relB / darker << " " << relR / darker;
    EXPECT_GT(relB / relR, 1.6);
    EXPECT_NEAR(relBAlike / relRAlike, 1.0, 0.08);
    // The fold is as deep in luminance either way.
    EXPECT_NEAR(lumOwn / darker, lumAlike / darker, 0.3 + 0.05 * lumAlike / darker);
}
