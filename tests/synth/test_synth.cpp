// Expression synthesis on a synthetic model and portrait (label "unit": no data, runs under ASan).
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/ftd/face_geometry.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/composite_alpha.hpp"
#include "core/synth/curve.hpp"
#include "core/synth/ratio_transfer.hpp"
#include "core/synth/synthesizer.hpp"
#include "core/synth/target.hpp"
#include "core/synth/target_warp.hpp"
#include "tests/support/synthetic_portrait.hpp"

using namespace ftd;
using mpeg4::FapVector;

namespace {

synth::TargetFace portraitTarget() { return test::syntheticPortraitTarget(); }

FapVector oneFap(int id, double value) {
    FapVector f{};
    f[*mpeg4::productFapIndex(id)] = value;
    return f;
}

// A moderate expression: jaw a little open, lip corners out, brows up.
FapVector expression() {
    FapVector f{};
    f[*mpeg4::productFapIndex(3)] = 120;   // open_jaw
    f[*mpeg4::productFapIndex(53)] = 90;   // stretch_l_cornerlip
    f[*mpeg4::productFapIndex(54)] = 90;   // stretch_r_cornerlip
    f[*mpeg4::productFapIndex(33)] = 100;  // raise_l_m_eyebrow
    f[*mpeg4::productFapIndex(34)] = 100;  // raise_r_m_eyebrow
    return f;
}

double psnr(const cv::Mat &a, const cv::Mat &b) {
    const double mse = cv::norm(a, b, cv::NORM_L2SQR) / static_cast<double>(a.total() * a.channels());
    return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99;
}

}  // namespace

TEST(Enrolment, GivenFpsMakeATargetWithItsRegionInside) {
    const synth::TargetFace t = portraitTarget();
    EXPECT_NEAR(t.eyeDistance, 100, 1e-9);
    EXPECT_NEAR(t.fapus.es * 1024, 100, 1e-9);
    EXPECT_EQ(t.control.size(), texture::kControlCount);
    EXPECT_EQ(t.region & cv::Rect(0, 0, t.image.cols, t.image.rows), t.region);
    // The region holds the face hull with room to move: the chin plus most of an eye distance.
    EXPECT_GE(t.region.br().y, std::min(t.image.rows, static_cast<int>(t.fps.at(2, 1).y + 80)));
}

TEST(Enrolment, RejectsATooSmallFaceAFaceOffTheImageAndDegenerateFps) {
    const cv::Mat img = test::syntheticPortrait();
    mpeg4::FeaturePoints small = test::syntheticPortraitFps();
    const Point c = small.at(9, 15);
    for (auto &p : small.points()) p = c + 0.3 * (p - c);  // 30 px between the pupils
    auto r = synth::enrolTarget(img, small);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::InvalidArgument);
    EXPECT_NE(r.error().message.find("too small"), std::string::npos) << r.error().message;
    synth::EnrolOptions lenient;
    lenient.minEyeDistance = 20;
    EXPECT_TRUE(synth::enrolTarget(img, small, lenient).ok());

    mpeg4::FeaturePoints off = test::syntheticPortraitFps({-140, 20});
    r = synth::enrolTarget(img, off);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("leaves the image"), std::string::npos) << r.error().message;

    mpeg4::FeaturePoints flat = test::syntheticPortraitFps();
    for (auto &p : flat.points()) p.y = 250;  // eyelids on one line: IRISD = 0
    r = synth::enrolTarget(img, flat, lenient);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, ErrorCode::Degenerate);

    EXPECT_EQ(synth::enrolTarget(cv::Mat(), test::syntheticPortraitFps()).error().code, ErrorCode::InvalidArgument);
}

// FAP k moves exactly its FP by FAP x FAPU along its axis, and nothing else moves but the two
// kinds of points the FAPs carry along (target_warp.hpp): the pupil of a closing eye keeps its
// fraction of the way between the lids, and the jaw-side cheek points take half of the chin's move.
TEST(TargetWarp, OneFapMovesExactlyItsFpByFapTimesFapu) {
    const synth::TargetFace t = portraitTarget();
    const synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
    const std::size_t chin = *mpeg4::productIndex({2, 1});
    const std::size_t jawSides[2] = {mpeg4::kFpCount + texture::kForeheadCount + 2,
                                     mpeg4::kFpCount + texture::kForeheadCount + 5};
    struct Eye { mpeg4::FeaturePointId upper, lower, pupil; };
    const Eye eyes[2] = {{{3, 1}, {3, 3}, {3, 5}}, {{3, 2}, {3, 4}, {3, 6}}};
    for (const double v : {60.0, -60.0}) {
        for (const auto &g : mpeg4::kProductFapGeometry) {
            const std::vector<Point> moved = warp.movedControl(oneFap(g.fapId, v));
            std::vector<Point> expected = t.control;
            const Point step = (v * t.fapus.of(g.unit)) * g.axis;
            expected[g.fpIndex] += step;
            if (g.fpIndex == chin) {
                for (std::size_t j : jawSides) expected[j] += 0.5 * step;
            }
            for (const Eye &e : eyes) {
                const std::size_t u = *mpeg4::productIndex(e.upper), l = *mpeg4::productIndex(e.lower),
                                  c = *mpeg4::productIndex(e.pupil);
                const double u0 = t.control[u].y, l0 = t.control[l].y, c0 = t.control[c].y;
                const double u1 = expected[u].y, l1 = expected[l].y;
                if (l1 - u1 < l0 - u0) expected[c].y = u1 + (c0 - u0) / (l0 - u0) * (l1 - u1);  // closing
            }
            for (std::size_t i = 0; i < moved.size(); ++i) {
                EXPECT_NEAR(moved[i].x, expected[i].x, 1e-9) << "FAP " << g.fapId << " = " << v << ", point " << i;
                EXPECT_NEAR(moved[i].y, expected[i].y, 1e-9) << "FAP " << g.fapId << " = " << v << ", point " << i;
            }
        }
    }
}

// A closing lid never folds over the pupil: shut (the upper lid on the lower one) the pupil lies
// between them, and opened wide it stays where it was.
TEST(TargetWarp, ThePupilStaysBetweenTheLids) {
    const synth::TargetFace t = portraitTarget();
    const synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
    const std::size_t u = *mpeg4::productIndex({3, 1}), l = *mpeg4::productIndex({3, 3}), c = *mpeg4::productIndex({3, 5});
    mpeg4::FapVector shut{};
    shut[*mpeg4::productFapIndex(19)] = 1024;  // the upper lid down by the whole IRISD
    std::vector<Point> m = warp.movedControl(shut);
    EXPECT_NEAR(m[u].y, t.control[l].y, 1e-6);
    EXPECT_GE(m[c].y, m[u].y - 1e-9);
    EXPECT_LE(m[c].y, m[l].y + 1e-9);
    mpeg4::FapVector wide{};
    wide[*mpeg4::productFapIndex(19)] = -500;
    m = warp.movedControl(wide);
    EXPECT_LT(m[u].y, t.control[u].y);
    EXPECT_DOUBLE_EQ(m[c].y, t.control[c].y);
}

TEST(TargetWarp, FixedAndMovingPartsGiveTheFullWarpsMaps) {
    const synth::TargetFace t = portraitTarget();
    const auto model = test::syntheticLinearModel();
    synth::TargetWarp warp(t, model->triangles, 10);
    const std::vector<Point> moved = warp.movedControl(expression());
    warp.setDestination(moved);
    std::vector<Point> source;  // any source: the model's shape
    for (const Point &p : model->neutralControl) source.push_back(1.7 * p);
    cv::Mat mx, my, cx, cy;
    warp.maps(source, mx, my);
    warp.maps(warp.cache(source), cx, cy);
    std::vector<Point> dst;
    for (const Point &p : moved) dst.push_back({p.x - t.region.x, p.y - t.region.y});
    const geometry::PiecewiseAffineWarp full(dst, model->triangles, t.region.size());
    cv::Mat fx, fy;
    full.maps(source, fx, fy);
    // Without folds (checked), the composed maps are the full warp's maps.
    std::vector<Point> neutral;
    for (const Point &p : t.control) neutral.push_back({p.x - t.region.x, p.y - t.region.y});
    ASSERT_TRUE(geometry::flippedTriangles(model->triangles, neutral, dst).empty());
    double worst = 0;
    for (int y = 0; y < fx.rows; ++y) {
        for (int x = 0; x < fx.cols; ++x) {
            if (!full.coverage().at<uchar>(y, x)) continue;
            worst = std::max({worst, double(std::abs(mx.at<float>(y, x) - fx.at<float>(y, x))),
                              double(std::abs(my.at<float>(y, x) - fy.at<float>(y, x))),
                              double(std::abs(cx.at<float>(y, x) - fx.at<float>(y, x))),
                              double(std::abs(cy.at<float>(y, x) - fy.at<float>(y, x)))});
        }
    }
    EXPECT_LT(worst, 1e-3);  // float maps of the same affine pieces
    EXPECT_FALSE(warp.movingTriangles().empty());
    EXPECT_LT(warp.movingTriangles().size(), model->triangles.size());
}

TEST(TargetWarp, CompositeTakesBaseAtZeroAlphaWarpedAtFullAndMixesBetween) {
    cv::Mat warped(1, 3, CV_8UC4), base(1, 3, CV_8UC3, cv::Scalar(10, 20, 30)), out(1, 3, CV_8UC3);
    warped.at<cv::Vec4b>(0, 0) = {200, 200, 200, 0};
    warped.at<cv::Vec4b>(0, 1) = {200, 200, 200, 255};
    warped.at<cv::Vec4b>(0, 2) = {210, 220, 230, 128};
    synth::compositeRegion(warped, base, out);
    EXPECT_EQ(out.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
    EXPECT_EQ(out.at<cv::Vec3b>(0, 1), cv::Vec3b(200, 200, 200));
    EXPECT_EQ(out.at<cv::Vec3b>(0, 2), cv::Vec3b(110, 120, 130));  // (10*127 + 210*128)/255 = 110.4
}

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

TEST(Synthesizer, ZeroFapsGiveBackTheTarget) {
    const synth::TargetFace t = portraitTarget();
    for (synth::Method m : {synth::Method::Ftd, synth::Method::Geometry}) {
        synth::SynthOptions o;
        o.method = m;
        auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t, o);
        ASSERT_TRUE(s.ok()) << s.error().message;
        auto f = s->render(FapVector{});
        ASSERT_TRUE(f.ok());
        // Outside the region: the same bytes. Inside: the target resampled twice (Btemp at 2x
        // the target's scale); measured 57.2 dB on this smooth texture (the Mona Lisa's
        // craquelure: 41.0 dB, see the data tests).
        cv::Mat outside = cv::Mat::ones(t.image.size(), CV_8UC1);
        outside(t.region).setTo(0);
        cv::Mat diff;
        cv::absdiff(*f, t.image, diff);
        cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
        EXPECT_EQ(cv::countNonZero(diff & outside), 0);
        EXPECT_GT(psnr((*f)(t.region), t.image(t.region)), 50.0) << synth::toString(m);
        // The ratio at zero FAPs is exactly 1: FTD equals geometry-only.
        if (m == synth::Method::Ftd) {
            double lo = 0, hi = 0;
            cv::minMaxLoc(s->lastRatio().reshape(1), &lo, &hi);
            EXPECT_EQ(lo, 1.0);
            EXPECT_EQ(hi, 1.0);
        }
    }
}

TEST(Synthesizer, OneFapMovesItsFeatureOnTheImage) {
    // raise_l_m_eyebrow (FAP 33, ENS = 60/1024 px) of 204.8 lifts the left brow's middle (4.3,
    // at (260, 190)) by exactly 12 px, onto a pixel centre.
    cv::Mat img = test::syntheticPortrait();
    const mpeg4::FeaturePoints fps = test::syntheticPortraitFps();
    const Point brow = fps.at(4, 3);
    ASSERT_EQ(brow, (Point{260, 190}));
    cv::circle(img, cv::Point(260, 190), 3, cv::Scalar(255, 255, 255), -1, cv::LINE_AA);
    auto t = synth::enrolTarget(img, fps);
    ASSERT_TRUE(t.ok());
    synth::SynthOptions o;
    o.method = synth::Method::Geometry;
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), *t, o);
    ASSERT_TRUE(s.ok());
    auto centroid = [&](const cv::Mat &frame) {
        cv::Mat grey, bright;
        cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
        const cv::Rect box(248, 166, 25, 37);
        cv::threshold(grey(box), bright, 200, 255, cv::THRESH_TOZERO);
        const cv::Moments mo = cv::moments(bright);
        return Point{box.x + mo.m10 / mo.m00, box.y + mo.m01 / mo.m00};
    };
    const Point before = centroid(*s->render(FapVector{}));
    const FapVector lift = oneFap(33, 204.8);
    const Point after = centroid(*s->render(lift));
    // The FP itself: the warp maps its new position exactly onto the neutral one in the target.
    EXPECT_NEAR(s->lastControl()[*mpeg4::productIndex({4, 3})].x, 260, 1e-9);
    EXPECT_NEAR(s->lastControl()[*mpeg4::productIndex({4, 3})].y, 178, 1e-9);
    cv::Mat mx, my;
    s->warp().maps(t->control, mx, my);
    const cv::Point q(260 - t->region.x, 178 - t->region.y);
    EXPECT_NEAR(mx.at<float>(q), 260, 1e-3);
    EXPECT_NEAR(my.at<float>(q), 190, 1e-3);
    // The dot around it follows: its pixels off the vertex move less (the neighbouring brow
    // points stay), measured 10.2 of the 12 px.
    EXPECT_NEAR(after.x - before.x, 0.0, 0.3);
    EXPECT_LT(after.y - before.y, -0.75 * 12);
    EXPECT_GT(after.y - before.y, -12.0 - 0.3);
}

TEST(Synthesizer, PixelsBeyondTheFeatherAreUntouched) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    cv::Mat frame;
    ASSERT_TRUE(s->render(expression(), frame).ok());
    // The moved face hull, with the corners below the jaw points that bound the rounded jaw,
    // grown by the feather's reach (alpha is 0 beyond it).
    const std::size_t hullCount = mpeg4::kFpCount + texture::kForeheadCount + texture::kCheekCount;
    const std::vector<Point> &c = s->lastControl();
    std::vector<cv::Point> pts, hull;
    for (std::size_t i = 0; i < hullCount; ++i) pts.emplace_back(cvRound(c[i].x), cvRound(c[i].y));
    for (std::size_t j : {hullCount - 4, hullCount - 1}) {  // the jaw-side cheek points
        pts.emplace_back(cvRound(c[j].x), cvRound(c[*mpeg4::productIndex({2, 1})].y));
    }
    cv::convexHull(pts, hull);
    cv::Mat reach(t.image.size(), CV_8UC1, cv::Scalar(0));
    cv::fillConvexPoly(reach, hull, cv::Scalar(255));
    const int r = static_cast<int>(std::ceil(4 * s->options().featherSigma * t.eyeDistance)) + 2;
    cv::dilate(reach, reach, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
    cv::Mat diff;
    cv::absdiff(frame, t.image, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::countNonZero(diff & ~reach), 0);
    EXPECT_GT(cv::countNonZero(diff & reach), 1000);  // and the face did change
    // A second frame into the same buffer rewrites the region only.
    ASSERT_TRUE(s->render(FapVector{}, frame).ok());
    cv::absdiff(frame, t.image, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    EXPECT_EQ(cv::countNonZero(diff & ~reach), 0);
}

TEST(Synthesizer, AnOpenedMouthGetsTeethAndADarkCavityAndAClosedOneNone) {
    const synth::TargetFace t = portraitTarget();
    synth::SynthOptions with, without;
    without.mouthCavity = false;
    with.method = without.method = synth::Method::Geometry;
    auto a = synth::Synthesizer::create(test::syntheticLinearModel(), t, with);
    auto b = synth::Synthesizer::create(test::syntheticLinearModel(), t, without);
    ASSERT_TRUE(a.ok() && b.ok());
    FapVector open{};
    open[*mpeg4::productFapIndex(3)] = 800;   // open_jaw
    open[*mpeg4::productFapIndex(5)] = -800;  // raise_b_midlip < 0: the lower lip 15.6 px down
    const cv::Mat fa = *a->render(open), fb = *b->render(open);
    const Point top = a->lastControl()[*mpeg4::productIndex({2, 2})], bottom = a->lastControl()[*mpeg4::productIndex({2, 3})];
    ASSERT_NEAR(bottom.y - top.y, 2 + 800 * t.fapus.mns, 1e-9);
    const synth::MouthCavity cavity = synth::MouthCavity::create(t);
    // Teeth in the band under the upper lip (a third of the 15.6 px opening), the cavity below.
    const cv::Rect teeth(cvRound(top.x) - 6, cvRound(top.y) + 1, 13, 3), deep(cvRound(top.x) - 6, cvRound(bottom.y) - 7, 13, 4);
    const double teethG = cv::mean(fa(teeth))[1], deepG = cv::mean(fa(deep))[1];
    EXPECT_NEAR(teethG, 0.85 * cavity.teethColour()[1], 20);
    EXPECT_LT(deepG, 0.5 * cavity.lipColour()[1]);
    EXPECT_GT(teethG, deepG + 40);
    EXPECT_GT(cv::norm(fa(deep), fb(deep), cv::NORM_L1) / deep.area(), 30);  // not the stretched lips
    // Closed: the two agree exactly.
    EXPECT_EQ(cv::norm(*a->render(FapVector{}), *b->render(FapVector{}), cv::NORM_INF), 0.0);
}

TEST(Synthesizer, LiuWithThePerformerAsItsOwnNeutralIsGeometryOnly) {
    // A' = A: the ratio is 1 and Liu reduces to warping the target.
    const synth::TargetFace t = portraitTarget();
    synth::SynthOptions lo, go;
    lo.method = synth::Method::Liu;
    go.method = synth::Method::Geometry;
    auto liu = synth::Synthesizer::create(test::syntheticLinearModel(), t, lo);
    auto geo = synth::Synthesizer::create(test::syntheticLinearModel(), t, go);
    ASSERT_TRUE(liu.ok() && geo.ok());
    const synth::PerformerFrame performer{test::syntheticPortrait({420, 480}, {10, 20}, 9), test::syntheticPortraitFps()};
    EXPECT_FALSE(liu->render(expression(), &performer).ok());  // no neutral yet
    ASSERT_TRUE(liu->setPerformerNeutral(performer).ok());
    EXPECT_FALSE(liu->render(expression()).ok());  // no current frame
    auto fl = liu->render(expression(), &performer);
    ASSERT_TRUE(fl.ok()) << fl.error().message;
    double lo2 = 0, hi2 = 0;
    cv::minMaxLoc(liu->lastRatio().reshape(1), &lo2, &hi2);
    EXPECT_NEAR(lo2, 1.0, 1e-6);
    EXPECT_NEAR(hi2, 1.0, 1e-6);
    // Geometry-only warps Btemp (resampled twice), Liu the target directly: close, not equal
    // (measured 55.4 dB).
    EXPECT_GT(psnr((*fl)(t.region), (*geo->render(expression()))(t.region)), 48.0);
}

// FAPs from the network are bounded (firmware's kMaxPacketFap = 1e5) but absurd for a face: the
// warp folds and flies off the image, and the render must still be a frame of the right size
// with everything outside the face region untouched.
TEST(Synthesizer, AbsurdFapsStillRenderInsideTheRegion) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    for (double big : {1e5, -1e5, 1e9}) {
        SCOPED_TRACE(big);
        FapVector f{};
        for (std::size_t i = 0; i < f.size(); ++i) f[i] = i % 2 ? big : -big / 3;
        auto frame = s->render(f);
        ASSERT_TRUE(frame.ok()) << frame.error().message;
        ASSERT_EQ(frame->size(), t.image.size());
        cv::Mat outside = cv::Mat::ones(t.image.size(), CV_8U);
        outside(t.region).setTo(0);
        cv::Mat diff;
        cv::absdiff(*frame, t.image, diff);
        cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
        EXPECT_EQ(cv::countNonZero(diff & outside), 0);
    }
}

TEST(Synthesizer, RejectsBadOptionsAndFaps) {
    const synth::TargetFace t = portraitTarget();
    synth::SynthOptions o;
    o.oversample = 8;
    EXPECT_FALSE(synth::Synthesizer::create(test::syntheticLinearModel(), t, o).ok());
    o = {};
    o.transfer.minRatio = 1.5;
    EXPECT_FALSE(synth::Synthesizer::create(test::syntheticLinearModel(), t, o).ok());
    EXPECT_FALSE(synth::Synthesizer::create(nullptr, t).ok());
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    FapVector bad{};
    bad[0] = std::nan("");
    EXPECT_FALSE(s->render(bad).ok());
    EXPECT_FALSE(synth::parseMethod("warp").ok());
    EXPECT_EQ(*synth::parseRatioMode("color"), synth::RatioMode::Colour);
}

// The lid drawn over a closing eye (eyelids.hpp): nothing at rest, the eyes' boxes only when they
// open wide (the eye at rest under the raised lids), and a wink changes the winking eye's box only.
TEST(EyeLids, AWinkCoversOnlyThatEyeAndRestDrawsNothing) {
    const synth::TargetFace t = portraitTarget();
    synth::SynthOptions with, without;
    without.eyeLids = false;
    auto a = synth::Synthesizer::create(test::syntheticLinearModel(), t, with);
    auto b = synth::Synthesizer::create(test::syntheticLinearModel(), t, without);
    ASSERT_TRUE(a.ok() && b.ok());
    FapVector wide{};
    wide[*mpeg4::productFapIndex(19)] = wide[*mpeg4::productFapIndex(20)] = -300;
    EXPECT_EQ(cv::norm(*a->render(FapVector{}), *b->render(FapVector{}), cv::NORM_INF), 0.0);
    cv::Mat wd;
    cv::absdiff(*a->render(wide), *b->render(wide), wd);
    FapVector wink{};  // the face's left eye (image right) shut
    wink[*mpeg4::productFapIndex(19)] = 900;
    wink[*mpeg4::productFapIndex(21)] = 124;
    const cv::Mat fa = *a->render(wink), fb = *b->render(wink);
    cv::Mat diff;
    cv::absdiff(fa, fb, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    const Point left = t.fps.at(3, 5), right = t.fps.at(3, 6);
    const double es = t.eyeDistance;
    const cv::Rect leftBox(cvRound(left.x - 0.45 * es), cvRound(left.y - 0.45 * es), cvRound(0.9 * es), cvRound(0.7 * es));
    const cv::Rect rightBox(cvRound(right.x - 0.45 * es), cvRound(right.y - 0.45 * es), cvRound(0.9 * es), cvRound(0.7 * es));
    EXPECT_GT(cv::countNonZero(diff(leftBox) > 8), 20);
    EXPECT_EQ(cv::countNonZero(diff(rightBox)), 0);
    cv::Mat outside = cv::Mat::ones(diff.size(), CV_8U);
    outside(leftBox).setTo(0);
    cv::cvtColor(wd, wd, cv::COLOR_BGR2GRAY);
    wd(rightBox).setTo(0);
    EXPECT_EQ(cv::countNonZero(wd & outside), 0);
    EXPECT_EQ(cv::countNonZero(diff & outside), 0);
    // The closure itself: 0 at rest, near 1 shut, each eye on its own.
    const synth::EyeLids lids = synth::EyeLids::create(t);
    mpeg4::FeaturePoints shut;
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) shut[i] = a->lastControl()[i];
    EXPECT_GT(lids.closure(shut, 0), 0.95);
    EXPECT_DOUBLE_EQ(lids.closure(shut, 1), 0.0);
    EXPECT_DOUBLE_EQ(lids.closure(t.fps, 0), 0.0);
}

// The head's roll turns the face (every control point but the far anchors) rigidly about the
// point between the nose base and the chin, and the renderer bounds it.
TEST(TargetWarp, HeadRollTurnsTheFaceAndLeavesTheAnchors) {
    const synth::TargetFace t = portraitTarget();
    synth::TargetWarp warp(t, test::syntheticLinearModel()->triangles, 10);
    const double roll = 0.1;
    const std::vector<Point> still = warp.movedControl(expression()), turned = warp.movedControl(expression(), synth::HeadPose{roll});
    const Point pivot = 0.5 * (t.fps.at(9, 15) + t.fps.at(2, 1));
    const std::size_t face = mpeg4::kFpCount + texture::kForeheadCount + texture::kCheekCount;
    for (std::size_t i = 0; i < still.size(); ++i) {
        Point expected = still[i];
        if (i < face) {
            const Point d = still[i] - pivot;
            expected = pivot + Point{std::cos(roll) * d.x - std::sin(roll) * d.y, std::sin(roll) * d.x + std::cos(roll) * d.y};
        }
        EXPECT_NEAR(turned[i].x, expected.x, 1e-9) << i;
        EXPECT_NEAR(turned[i].y, expected.y, 1e-9) << i;
    }
    // The eye line of the rendered control points turns by the roll, up to the bound.
    synth::SynthOptions o;
    o.maxRollDegrees = 5;
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t, o);
    ASSERT_TRUE(s.ok());
    cv::Mat frame;
    for (const double r : {0.05, 0.5}) {
        ASSERT_TRUE(s->render(FapVector{}, frame, nullptr, synth::HeadPose{r}).ok());
        const Point a = s->lastControl()[*mpeg4::productIndex({3, 7})], b = s->lastControl()[*mpeg4::productIndex({3, 8})];
        const Point a0 = t.fps.at(3, 7), b0 = t.fps.at(3, 8);
        const double turnedBy = std::atan2((a - b).y, (a - b).x) - std::atan2((a0 - b0).y, (a0 - b0).x);
        EXPECT_NEAR(turnedBy, std::min(r, 5 * 3.14159265358979323846 / 180), 1e-9);
    }
    // The whole warp per frame gives what a fresh warp to the same points gives.
    warp.setDestination(turned);
    const auto model = test::syntheticLinearModel();  // held: the loop below reads into it
    std::vector<Point> source;
    for (const Point &p : model->neutralControl) source.push_back(1.7 * p);
    cv::Mat mx, my, fx, fy;
    warp.maps(warp.cache(source), mx, my);
    std::vector<Point> dst;
    for (const Point &p : turned) dst.push_back({p.x - t.region.x, p.y - t.region.y});
    geometry::PiecewiseAffineWarp(dst, model->triangles, t.region.size()).maps(source, fx, fy);
    EXPECT_EQ(cv::norm(mx, fx, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(my, fy, cv::NORM_INF), 0.0);
}

// A shut eye is covered by skin: the lid is filled from the skin around the eye, not from the
// iris and the lashes of the squeezed eye under it (they bled up into it as a dark smear: the
// grey just above a lid most of the way down was 114.8 against the cheek's 150.8, now 149.7).
TEST(EyeLids, AShutLidIsSkinNotTheIrisSmearedUp) {
    const synth::TargetFace t = portraitTarget();
    auto s = synth::Synthesizer::create(test::syntheticLinearModel(), t);
    ASSERT_TRUE(s.ok());
    FapVector shut{};
    shut[*mpeg4::productFapIndex(19)] = 700;  // the face's left eye, most of the way closed
    const cv::Mat f = *s->render(shut);
    cv::Mat grey;
    cv::cvtColor(f, grey, cv::COLOR_BGR2GRAY);
    const auto &c = s->lastControl();
    const Point lid = c[*mpeg4::productIndex({3, 1})], pupil = t.fps.at(3, 5);
    const double es = t.eyeDistance;
    // Just above the shut lid's edge, where the iris was; and the cheek under the eye.
    const cv::Rect covered(cvRound(pupil.x - 0.06 * es), cvRound(lid.y - 0.09 * es), cvRound(0.12 * es), cvRound(0.05 * es));
    const cv::Rect cheek(cvRound(pupil.x - 0.06 * es), cvRound(pupil.y + 0.35 * es), cvRound(0.12 * es), cvRound(0.05 * es));
    const double lidGrey = cv::mean(grey(covered))[0], skinGrey = cv::mean(grey(cheek))[0];
    cv::Mat rest;
    cv::cvtColor(t.image, rest, cv::COLOR_BGR2GRAY);
    const double irisGrey = cv::mean(rest(cv::Rect(cvRound(pupil.x) - 2, cvRound(pupil.y) - 2, 5, 5)))[0];
    ASSERT_LT(irisGrey, 0.6 * skinGrey) << "the synthetic eye must be darker than its skin for this test";
    EXPECT_GT(lidGrey, 0.85 * skinGrey) << "lid " << lidGrey << ", skin " << skinGrey << ", iris " << irisGrey;
}

// With the portrait's own jaw line the composite follows it: opaque on and a little outside it
// (the chin's cast shadow moves with the chin), clear further out (the neck keeps its pixels),
// whatever its shape, where the rounded-jaw fallback has one shape for every face.
TEST(CompositeAlpha, FollowsThePortraitsOwnJawLine) {
    const synth::TargetFace t = portraitTarget();
    const std::vector<Point> &c = t.control;
    const std::size_t jawL = mpeg4::kFpCount + texture::kForeheadCount + 2, jawR = mpeg4::kFpCount + texture::kForeheadCount + 5;
    const Point chin = c[*mpeg4::productIndex({2, 1})];
    // A jaw line: half an ellipse from ear to ear, through the jaw-side cheek points' height and
    // a little above the chin FP.
    const double cx = 0.5 * (c[jawL].x + c[jawR].x), cy = 0.5 * (c[jawL].y + c[jawR].y);
    const double a = 0.55 * std::abs(c[jawR].x - c[jawL].x), b = chin.y - 3 - cy;
    ASSERT_GT(b, 10);
    std::vector<Point> jaw;
    for (int k = 0; k < 17; ++k) {
        const double th = 3.14159265358979 * (k - 2) / 12.0;  // from above the ears' line round under the chin
        jaw.push_back({cx - a * std::cos(th), cy + b * std::sin(th)});
    }
    const double sigma = 4;
    const cv::Mat withJaw = synth::compositeAlpha(c, jaw, t.image.size(), sigma);
    const cv::Mat without = synth::compositeAlpha(c, {}, t.image.size(), sigma);
    int checked = 0;
    for (int k = 5; k <= 11; ++k) {  // the lower jaw, chin included
        const Point p = jaw[static_cast<std::size_t>(k)];
        const Point out = p - Point{cx, cy};
        const Point n = out / norm(out);
        const auto at = [&](const cv::Mat &m, Point q) { return static_cast<int>(m.at<uchar>(cvRound(q.y), cvRound(q.x))); };
        EXPECT_GE(at(withJaw, p - 2 * sigma * n), 240) << k;
        EXPECT_GE(at(withJaw, p), 200) << k;
        EXPECT_LE(at(withJaw, p + 6 * sigma * n), 5) << k;
        ++checked;
    }
    EXPECT_EQ(checked, 7);
    // This jaw is wider than the fallback's rounded one: low on its side, only the jaw line's
    // hull reaches it.
    const Point side = jaw[5];
    const int w = withJaw.at<uchar>(cvRound(side.y), cvRound(side.x)), wo = without.at<uchar>(cvRound(side.y), cvRound(side.x));
    EXPECT_GT(w, wo + 100) << "with the jaw line " << w << ", without " << wo;
}
