// The ratio's conditioning for a target (core/synth/ratio_transfer.hpp) on a synthetic model
// (label "unit": no data, runs under ASan).
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/ftd/regions.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/ratio_transfer.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;
using mpeg4::FapVector;

TEST(RatioTransfer, FastPathEqualsTheImageConditioningOfTheReconstructedRatio) {
    const auto model = test::syntheticLinearModel();
    const texture::EriLayout &layout = model->eriLayout();
    const Eigen::VectorXf zeros = Eigen::VectorXf::Zero(layout.dims());
    const cv::Mat offSupport = layout.toImage(zeros.data());
    cv::Mat support;
    cv::extractChannel(cv::Scalar::all(1) - offSupport, support, 0);
    const cv::Mat neutral = layout.prepare(model->neutralCrop);
    const float coefficients[3] = {4.0f, -3.0f, 2.5f};
    std::vector<float> raw(static_cast<std::size_t>(layout.dims()));
    model->pca.reconstruct(coefficients, raw.data());
    const cv::Mat rawImage = layout.toImage(raw.data());
    for (synth::RatioMode mode : {synth::RatioMode::Luma, synth::RatioMode::Colour, synth::RatioMode::Raw}) {
        for (bool gain : {false, true}) {
            synth::TransferOptions o = mode == synth::RatioMode::Raw ? synth::TransferOptions::raw(*model) : synth::TransferOptions{};
            o.mode = mode;
            o.normaliseGain = gain && mode != synth::RatioMode::Raw;
            o.restIsOne = false;  // conditionRatio() has no model to predict the rest with
            o.minRatio = 0.25;
            o.maxRatio = 4;
            auto t = synth::RatioTransfer::create(*model, o);
            ASSERT_TRUE(t.ok()) << t.error().message;
            cv::Mat fast;
            t->ratio(coefficients, fast);
            cv::Mat mask;
            cv::resize(synth::transferMask(*model, o), mask, layout.size(), 0, 0, cv::INTER_AREA);
            const double es = texture::controlEyeDistance(model->neutralControl);
            const cv::Mat slow = synth::conditionRatio(rawImage, neutral, support, mask, o,
                                                       o.blurSigma * model->eri.scale, model->eri.epsilon,
                                                       o.broadSigma * es * model->eri.scale);
            ASSERT_EQ(fast.type(), slow.type());
            EXPECT_LT(cv::norm(fast, slow, cv::NORM_INF), 2e-4) << synth::toString(mode) << " gain " << gain;
            // Something is applied, and nothing off the transfer mask.
            EXPECT_GT(cv::norm(fast - cv::Scalar::all(1), cv::NORM_INF), 0.01);
            for (int i = 0; i < mask.rows * mask.cols; ++i) {
                if (mask.ptr<float>()[i] > 0) continue;
                for (int c = 0; c < fast.channels(); ++c) ASSERT_EQ(fast.ptr<float>()[i * fast.channels() + c], 1.0f);
            }
        }
    }
}

// A model whose prediction at rest is not 1 (its PCA mean carries a pattern: the mean of the
// training expressions, a fringe that moved): without step 5 a calm visitor prints that pattern
// on the portrait; with it the ratio at zero FAPs is exactly 1, and an expression's ratio is its
// ratio relative to the rest.
TEST(RatioTransfer, RestMeansRestTheNeutralsPredictionIsOne) {
    auto biased = std::make_shared<texture::FtdModel>(*test::syntheticLinearModel());
    for (Eigen::Index i = 0; i < biased->pca.mean.size(); ++i) {
        biased->pca.mean[i] = 1.0f + 0.08f * static_cast<float>(std::sin(0.01 * static_cast<double>(i)));
    }
    const int k = biased->pca.components();
    std::vector<float> rest(static_cast<std::size_t>(k)), smile(static_cast<std::size_t>(k));
    biased->predictCoefficients(FapVector{}, rest.data());
    FapVector f{};
    f[*mpeg4::productFapIndex(53)] = 300;  // stretch_l_cornerlip
    biased->predictCoefficients(f, smile.data());
    synth::TransferOptions o;
    o.restIsOne = false;
    auto before = synth::RatioTransfer::create(*biased, o);
    o.restIsOne = true;
    auto after = synth::RatioTransfer::create(*biased, o);
    ASSERT_TRUE(before.ok() && after.ok());
    cv::Mat r0, r1, e0, e1;
    before->ratio(rest.data(), r0);
    after->ratio(rest.data(), r1);
    EXPECT_GT(cv::norm(r0 - cv::Scalar::all(1), cv::NORM_INF), 0.02) << "the bias shows without step 5";
    EXPECT_LT(cv::norm(r1 - cv::Scalar::all(1), cv::NORM_INF), 1e-5) << "and not with it";
    before->ratio(smile.data(), e0);
    after->ratio(smile.data(), e1);
    EXPECT_GT(cv::norm(e1 - cv::Scalar::all(1), cv::NORM_INF), 0.005) << "an expression still shows";
    // Where the transfer mask is whole, the ratio is the expression's over the rest's.
    const cv::Mat &mask = after->mask();
    int checked = 0;
    for (int i = 0; i < mask.rows * mask.cols; ++i) {
        if (mask.ptr<float>()[i] < 0.999f) continue;
        EXPECT_NEAR(e1.ptr<float>()[i], e0.ptr<float>()[i] / r0.ptr<float>()[i], 1e-4);
        ++checked;
    }
    EXPECT_GT(checked, 100);
}

TEST(RatioTransfer, TextureStrengthIsTheGainTimesTheGate) {
    synth::TransferOptions o = synth::TransferOptions::raw(*test::syntheticLinearModel());
    EXPECT_EQ(synth::textureStrength(o, 0.0), 1.0);  // the model's ratio as learnt: no gate, gain 1
    o.textureGain = 1.5;
    o.gateLow = 0.02;
    o.gateHigh = 0.10;
    EXPECT_EQ(synth::textureStrength(o, 0.0), 0.0);
    EXPECT_EQ(synth::textureStrength(o, 0.02), 0.0);
    EXPECT_NEAR(synth::textureStrength(o, 0.06), 0.75, 1e-12);  // smoothstep(0.5) = 0.5
    EXPECT_EQ(synth::textureStrength(o, 0.10), 1.5);
    EXPECT_EQ(synth::textureStrength(o, 5.0), 1.5);
    // The energy: one FAP of 1024 units of ES (the eye separation) is one eye distance: 1.
    mpeg4::Fapus u;
    u.es = 60;
    u.ens = u.mns = u.mw = u.irisd = 30;
    mpeg4::FapVector f{};
    EXPECT_EQ(synth::expressionEnergy(f, u), 0.0);
    bool tried = false;
    for (std::size_t i = 0; i < mpeg4::kProductFapCount && !tried; ++i) {
        if (mpeg4::kProductFapGeometry[i].unit != mpeg4::Fapu::ES) continue;
        f[i] = 1024;
        EXPECT_NEAR(synth::expressionEnergy(f, u), 1.0, 1e-12);
        tried = true;
    }
    EXPECT_TRUE(tried) << "no product FAP is in ES";
}

// The gate per region: each region's energy is expressionEnergy()'s scale for the FAP groups
// that wrinkle it. Hand values: ES 60 px, ENS 30 px, so 102.4 ENS units are 3 px = 0.05 ES.
// (FAPU sizes as Fapus holds them: per 1024.)
TEST(RatioTransfer, AFrownOpensTheForeheadsGateAndNotTheMouths) {
    mpeg4::Fapus u;
    u.es = 60;
    u.ens = u.mns = u.mw = u.irisd = 30;
    mpeg4::FapVector frown{};
    // The brows down and squeezed (31-38, MPEG-4 group 4) by 0.05 ES each.
    for (int fap = 31; fap <= 38; ++fap) {
        const std::size_t i = *mpeg4::productFapIndex(fap);
        frown[i] =
            -0.05 * u.es * 1024 / u.of(mpeg4::kProductFapGeometry[i].unit);  // ENS; 37, 38 in ES
    }
    // The whole face: eight FAPs of 0.05 ES, 8 x 0.0025 = 0.02, the gate's lower end: no texture.
    EXPECT_NEAR(synth::expressionEnergy(frown, u), 0.02, 1e-12);
    const auto e = synth::regionExpressionEnergy(frown, u);
    // Forehead and eyes: the brows' energy, 31 x 0.0025; cheeks and mouth: the face's.
    EXPECT_NEAR(e[0], 31 * 0.0025, 1e-12);
    EXPECT_NEAR(e[1], 31 * 0.0025, 1e-12);
    EXPECT_NEAR(e[2], 0.02, 1e-12);
    EXPECT_NEAR(e[3], 0.02, 1e-12);
    // A squint (the lids alone, 19-22, 0.05 ES each) opens the eyes' gate and no other.
    mpeg4::FapVector squint{};
    for (int fap = 19; fap <= 22; ++fap) {
        const std::size_t i = *mpeg4::productFapIndex(fap);
        squint[i] = 0.05 * u.es * 1024 / u.of(mpeg4::kProductFapGeometry[i].unit);
    }
    const auto q = synth::regionExpressionEnergy(squint, u);
    EXPECT_NEAR(q[1], 31 * 0.0025, 1e-12);
    for (std::size_t r : {0u, 2u, 3u}) EXPECT_NEAR(q[r], 4 * 0.0025, 1e-12) << "region " << r;
    synth::TransferOptions o;  // gain 2, gate 0.02..0.10, per region
    const synth::RegionStrengths s = synth::textureStrengths(o, frown, u);
    const float open = static_cast<float>(synth::textureStrength(o, 31 * 0.0025));
    EXPECT_GT(open, 0.8f * static_cast<float>(o.textureGain));  // smoothstep(0.72) = 0.81
    EXPECT_EQ(s[0], open);
    EXPECT_EQ(s[1], open);
    EXPECT_LT(s[2], 1e-6f);  // cheeks and mouth: the face's gate, closed
    EXPECT_LT(s[3], 1e-6f);
    // The face's energy is a floor: a yawn's jaw opens the forehead's gate as it did.
    mpeg4::FapVector yawn{};
    yawn[*mpeg4::productFapIndex(3)] = 0.4 * u.es * 1024 / u.mns;  // open_jaw, 0.4 ES: energy 0.16
    const synth::RegionStrengths y = synth::textureStrengths(o, yawn, u);
    for (float v : y) EXPECT_EQ(v, static_cast<float>(o.textureGain));
    o.gatePerRegion = false;  // one gate: closed for all four (0.02 up to rounding)
    for (float v : synth::textureStrengths(o, frown, u)) EXPECT_LT(v, 1e-6f);

    // Every FAP moved alike (0.05 ES each, whatever its unit): every region's energy is the face's.
    mpeg4::FapVector alike{};
    for (std::size_t i = 0; i < mpeg4::kProductFapCount; ++i) {
        alike[i] = 0.05 * u.es * 1024 / u.of(mpeg4::kProductFapGeometry[i].unit);
    }
    const double whole = synth::expressionEnergy(alike, u);
    EXPECT_NEAR(whole, 31 * 0.0025, 1e-9);
    for (double v : synth::regionExpressionEnergy(alike, u)) EXPECT_NEAR(v, whole, 1e-9);
}

// Strengths per region are blended by the regions' masks: the forehead's texture alone leaves the
// mouth's pixels exactly 1 and the forehead's as a uniform strength gives them; four equal
// strengths are the uniform call.
TEST(RatioTransfer, RegionStrengthsBlendByTheRegionsMasks) {
    const auto model = test::syntheticLinearModel();
    auto t = synth::RatioTransfer::create(*model, synth::TransferOptions{});
    ASSERT_TRUE(t.ok());
    const float c[3] = {3.0f, -2.0f, 1.0f};
    cv::Mat uniform, equal, forehead, full;
    t->ratio(c, uniform, 0.7f);
    t->ratio(c, equal, synth::RegionStrengths{0.7f, 0.7f, 0.7f, 0.7f});
    EXPECT_LT(cv::norm(uniform, equal, cv::NORM_INF), 1e-5);
    t->ratio(c, forehead, synth::RegionStrengths{1.0f, 0.0f, 0.0f, 0.0f});
    t->ratio(c, full, 1.0f);
    const auto masks =
        texture::regionMasks(model->neutralControl, model->layout.size, t->size(),
                             0.1 * texture::controlEyeDistance(model->neutralControl));
    int mouthPixels = 0, foreheadPixels = 0, foreheadShows = 0;
    const int ch = forehead.channels();
    for (int i = 0; i < forehead.rows * forehead.cols; ++i) {
        for (int k = 0; k < ch; ++k) {
            const float v = forehead.ptr<float>()[i * ch + k], w = full.ptr<float>()[i * ch + k];
            if (masks[0].ptr<float>()[i] == 0.0f) {
                ASSERT_EQ(v, 1.0f) << "pixel " << i << " is not the forehead's";
                mouthPixels += masks[3].ptr<float>()[i] == 1.0f;
            } else if (masks[0].ptr<float>()[i] == 1.0f) {
                EXPECT_NEAR(v, w, 1e-6);
                ++foreheadPixels;
                foreheadShows += std::abs(w - 1.0f) > 1e-3f;
            }
        }
    }
    EXPECT_GT(mouthPixels, 50);
    EXPECT_GT(foreheadPixels, 50);
    EXPECT_GT(foreheadShows, 10);
}

TEST(RatioTransfer, StrengthScalesTheDeviation) {
    const auto model = test::syntheticLinearModel();
    auto t = synth::RatioTransfer::create(*model, synth::TransferOptions{});
    ASSERT_TRUE(t.ok());
    const float c[3] = {3.0f, -2.0f, 1.0f};
    cv::Mat one, half, none;
    t->ratio(c, one);
    t->ratio(c, half, 0.5f);
    t->ratio(c, none, 0.0f);
    EXPECT_LT(cv::norm(none - cv::Scalar::all(1), cv::NORM_INF), 1e-7);
    EXPECT_LT(cv::norm((half - cv::Scalar::all(1)) * 2 - (one - cv::Scalar::all(1)), cv::NORM_INF), 1e-5);
    EXPECT_GT(cv::norm(one - cv::Scalar::all(1), cv::NORM_INF), 0.01);
}

TEST(RatioTransfer, GainNormalisationRemovesAGlobalBrightnessChange) {
    auto m = std::const_pointer_cast<texture::FtdModel>(test::syntheticLinearModel());
    // The first component made a uniform brightening: a gain change, nothing local.
    m->pca.basis.col(0).setConstant(1.0f / std::sqrt(static_cast<float>(m->pca.basis.rows())));
    const float c[3] = {20.0f, 0.0f, 0.0f};  // +23% everywhere
    cv::Mat r;
    synth::TransferOptions o;
    o.blurSigma = 0;
    synth::RatioTransfer::create(*m, o)->ratio(c, r);
    EXPECT_LT(cv::norm(r - cv::Scalar::all(1), cv::NORM_INF), 1e-4);  // float rounding (measured 4e-5)
    // With smoothing, the support's edge blurs into 1: a residual there (measured 0.009).
    o.blurSigma = 2;
    synth::RatioTransfer::create(*m, o)->ratio(c, r);
    EXPECT_LT(cv::norm(r - cv::Scalar::all(1), cv::NORM_INF), 0.02);
    // Taking the broad shading out removes it too (a uniform change is as broad as it gets)...
    o.normaliseGain = false;
    synth::RatioTransfer::create(*m, o)->ratio(c, r);
    EXPECT_LT(cv::norm(r - cv::Scalar::all(1), cv::NORM_INF), 0.02);
    // ...and with neither, it shows.
    o.broadSigma = 0;
    synth::RatioTransfer::create(*m, o)->ratio(c, r);
    EXPECT_GT(cv::norm(r - cv::Scalar::all(1), cv::NORM_INF), 0.2);
}

// Broad shading goes, a crease stays: a component that is a wide bump plus a thin line.
TEST(RatioTransfer, BroadShadingIsTakenOutFoldsStay) {
    auto m = std::make_shared<texture::FtdModel>(*test::syntheticLinearModel(false));
    const texture::EriLayout &layout = m->eriLayout();
    const cv::Mat off = layout.toImage(Eigen::VectorXf::Zero(layout.dims()).eval().data());
    // The component: a Gaussian bump of sigma 0.4 eye distances over the face, and a line one
    // pixel wide across it, both of amplitude 1 per unit.
    const double es = texture::controlEyeDistance(m->neutralControl) * m->eri.scale;
    cv::Mat bump(off.size(), CV_32FC1), line(off.size(), CV_32FC1, cv::Scalar(0));
    const cv::Point2f centre(off.cols / 2.0f, off.rows / 2.0f);
    for (int y = 0; y < off.rows; ++y) {
        for (int x = 0; x < off.cols; ++x) {
            const double d2 = (x - centre.x) * (x - centre.x) + (y - centre.y) * (y - centre.y);
            bump.at<float>(y, x) = static_cast<float>(std::exp(-d2 / (2 * 0.16 * es * es)));
        }
    }
    cv::line(line, {0, static_cast<int>(centre.y)}, {off.cols - 1, static_cast<int>(centre.y)}, cv::Scalar(1), 1);
    std::vector<float> bumpVec, lineVec;
    for (int i = 0; i < static_cast<int>(off.total()); ++i) {
        if (off.ptr<float>()[i] != 0) continue;
        bumpVec.push_back(bump.ptr<float>()[i]);
        lineVec.push_back(line.ptr<float>()[i]);
    }
    ASSERT_EQ(static_cast<int>(bumpVec.size()), layout.dims());
    for (int i = 0; i < layout.dims(); ++i) {
        m->pca.basis(i, 0) = 0.05f * bumpVec[static_cast<std::size_t>(i)] + 0.05f * lineVec[static_cast<std::size_t>(i)];
    }
    m->pca.mean.setOnes();
    const float c[3] = {1.0f, 0.0f, 0.0f};
    synth::TransferOptions o;
    o.blurSigma = 0;
    o.normaliseGain = false;
    o.restIsOne = false;
    cv::Mat keep, cut;
    o.broadSigma = 0;
    synth::RatioTransfer::create(*m, o)->ratio(c, keep);
    o.broadSigma = 0.12;
    synth::RatioTransfer::create(*m, o)->ratio(c, cut);
    const cv::Point above(static_cast<int>(centre.x), static_cast<int>(centre.y) - static_cast<int>(0.1 * es));
    const cv::Point on(static_cast<int>(centre.x), static_cast<int>(centre.y));
    const float keepAbove = keep.at<float>(above) - 1, cutAbove = cut.at<float>(above) - 1;
    const float keepLine = keep.at<float>(on) - keep.at<float>(above), cutLine = cut.at<float>(on) - cut.at<float>(above);
    EXPECT_GT(keepAbove, 0.04f) << "the bump shows without the high-pass";
    EXPECT_LT(std::abs(cutAbove), 0.25f * keepAbove) << "and mostly goes with it";
    EXPECT_GT(cutLine, 0.8f * keepLine) << "the line stays";
}

// A fringe: a dark diagonal strand over the performer's forehead, and a dark spot (a nostril, a
// mole) on the cheek. The skin weight drops on both; with a hair margin the ratio also fades
// out next to the strand (where the fringe's edge moves), and only above the brows.
TEST(RatioTransfer, HairMarginGrowsTheHairAboveTheBrowsOnly) {
    auto m = std::make_shared<texture::FtdModel>(*test::syntheticLinearModel());
    const std::vector<Point> &c = m->neutralControl;
    const double es = texture::controlEyeDistance(c);
    double browTop = 1e9;
    for (int i = 1; i <= 6; ++i) browTop = std::min(browTop, c[*mpeg4::productIndex({4, i})].y);
    const Point nose = c[*mpeg4::productIndex({9, 15})];
    cv::Mat crop(m->neutralCrop.size(), CV_8UC3, cv::Scalar(120, 150, 170));
    // The strand: 4 px wide, from 0.45 es above the brows at the face's centre down to the right.
    const cv::Point s0(cvRound(nose.x - 0.3 * es), cvRound(browTop - 0.45 * es));
    const cv::Point s1(cvRound(nose.x + 0.3 * es), cvRound(browTop - 0.15 * es));
    cv::line(crop, s0, s1, cv::Scalar(30, 30, 30), 4);
    const cv::Point spot(cvRound(nose.x + 0.45 * es), cvRound(nose.y));
    cv::circle(crop, spot, 3, cv::Scalar(30, 30, 30), cv::FILLED);
    m->neutralCrop = crop;
    synth::TransferOptions o;
    o.hairMargin = 0;
    const cv::Mat plain = synth::transferMask(*m, o);
    o.hairMargin = 0.1;
    const cv::Mat grown = synth::transferMask(*m, o);
    const cv::Point mid((s0.x + s1.x) / 2, (s0.y + s1.y) / 2);
    // 0.09 eye distances below the strand (0.08 across it: it runs at about 27 degrees).
    const cv::Point beside(mid.x, cvRound(mid.y + 0.09 * es));
    const cv::Point belowSpot(spot.x, cvRound(spot.y + 0.1 * es));
    const cv::Point farAbove(cvRound(nose.x - 0.3 * es), cvRound(browTop - 0.15 * es));
    EXPECT_LT(plain.at<float>(mid), 0.2f) << "the skin weight finds the strand";
    EXPECT_LT(grown.at<float>(mid), 0.2f);
    EXPECT_GT(plain.at<float>(beside), 0.8f) << "but not the skin beside it";
    EXPECT_LT(grown.at<float>(beside), 0.1f) << "the margin does";
    EXPECT_LT(plain.at<float>(spot), 0.2f);
    EXPECT_FLOAT_EQ(grown.at<float>(belowSpot), plain.at<float>(belowSpot)) << "below the brows nothing grows";
    EXPECT_GT(plain.at<float>(belowSpot), 0.8f);
    EXPECT_NEAR(grown.at<float>(farAbove), plain.at<float>(farAbove), 0.02f) << "far from hair, skin stays";
    EXPECT_GT(plain.at<float>(farAbove), 0.8f);
    o.hairMargin = 1.0;
    EXPECT_FALSE(synth::RatioTransfer::create(*m, o).ok());
}

TEST(RatioTransfer, TheLimitsHold) {
    const auto model = test::syntheticLinearModel();
    synth::TransferOptions o;
    o.minRatio = 0.8;
    o.maxRatio = 1.25;
    auto t = synth::RatioTransfer::create(*model, o);
    ASSERT_TRUE(t.ok());
    const float c[3] = {300.0f, -300.0f, 300.0f};  // far beyond any training frame
    cv::Mat r;
    t->ratio(c, r);
    double lo = 0, hi = 0;
    cv::minMaxLoc(r.reshape(1), &lo, &hi);
    EXPECT_GE(lo, 0.8 - 1e-6);
    EXPECT_LE(hi, 1.25 + 1e-6);
    EXPECT_LT(lo, 0.81);  // they were reached
    EXPECT_GT(hi, 1.24);
    o.maxRatio = 0.9;
    EXPECT_FALSE(synth::RatioTransfer::create(*model, o).ok());
}
