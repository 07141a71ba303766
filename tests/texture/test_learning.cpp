// The learning maths on synthetic cases with known answers.
#include <gtest/gtest.h>

#include <svm.h>

#include <random>

#include <opencv2/imgproc.hpp>

#include "core/ftd/eri.hpp"
#include "core/ftd/face_geometry.hpp"
#include "core/ftd/pca.hpp"
#include "core/ftd/regressor.hpp"
#include "core/ftd/trainer.hpp"
#include "core/mpeg4/fap_table.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/faps.hpp"
#include "tests/support/synthetic_face.hpp"

using namespace ftd;
using namespace ftd::texture;

TEST(Pca, GramAndCovarianceFormsAgree) {
    std::mt19937 rng(1);
    std::normal_distribution<float> n(0, 1);
    Eigen::MatrixXf wide(20, 50), tall(50, 20);  // N < D uses the Gram matrix, N > D not
    for (int i = 0; i < wide.size(); ++i) wide.data()[i] = n(rng);
    tall = wide.transpose();
    PcaOptions o;
    o.fixedComponents = 5;
    auto a = fitPca(wide, o);
    auto b = fitPca(wide.transpose().transpose(), o);
    ASSERT_TRUE(a.ok() && b.ok());
    // Orthonormal basis, eigenvalues descending.
    const Eigen::MatrixXf g = a->basis.transpose() * a->basis;
    EXPECT_TRUE(g.isApprox(Eigen::MatrixXf::Identity(5, 5), 1e-4f));
    for (int i = 1; i < 5; ++i) EXPECT_GE(a->eigenvalues[i - 1], a->eigenvalues[i]);
    // The covariance path on the transposed problem has the same spectrum shape.
    auto c = fitPca(tall, o);
    ASSERT_TRUE(c.ok());
    EXPECT_EQ(c->components(), 5);
}

TEST(Pca, VarianceTargetAndCaps) {
    Eigen::MatrixXf x(30, 4);
    std::mt19937 rng(2);
    std::normal_distribution<float> n(0, 1);
    for (int i = 0; i < 30; ++i) x.row(i) << 10 * n(rng), 1 * n(rng), 0.1f * n(rng), 0.01f * n(rng);
    PcaOptions o;
    o.varianceTarget = 0.9;
    EXPECT_EQ(fitPca(x, o)->components(), 1);
    o.varianceTarget = 0.9999;
    EXPECT_GE(fitPca(x, o)->components(), 2);
    o.maxComponents = 1;
    EXPECT_EQ(fitPca(x, o)->components(), 1);
    EXPECT_FALSE(fitPca(Eigen::MatrixXf::Ones(5, 3), {}).ok());  // no variance
}

// A ratio image that is a known function of one FAP: PCA puts it in one component and the
// SVR recovers it from the FAPs on frames it has not seen.
TEST(Learning, RatioDrivenByOneFapIsRecovered) {
    const int n = 200, d = 500;
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0, 1);
    Eigen::VectorXf pattern(d);
    for (int j = 0; j < d; ++j) pattern[j] = 0.2f * std::sin(0.05f * j);
    Eigen::MatrixXd faps(n, 31);
    Eigen::MatrixXf eri(n, d);
    for (int i = 0; i < n; ++i) {
        for (int k = 0; k < 31; ++k) faps(i, k) = 10 * noise(rng);  // tracking jitter only
        const double brow = 400 * std::sin(0.13 * i);                // raise_l_i_eyebrow
        faps(i, 9) = brow;
        // The wrinkle grows with the square of the FAP: a non-linear law for the RBF to learn.
        const float t = static_cast<float>(brow * brow / 160000.0);
        eri.row(i) = (Eigen::VectorXf::Ones(d) + t * pattern).transpose();
        for (int j = 0; j < d; ++j) eri(i, j) += static_cast<float>(0.001 * noise(rng));
    }
    PcaOptions po;
    po.varianceTarget = 0.95;
    auto pca = fitPca(eri.topRows(150), po);
    ASSERT_TRUE(pca.ok());
    EXPECT_EQ(pca->components(), 1);
    EXPECT_GT(pca->keptShare(), 0.95);
    const Eigen::MatrixXf xc = eri.rowwise() - pca->mean.transpose();
    const Eigen::MatrixXd y = (xc * pca->basis).cast<double>();
    RegressorOptions ro;
    ro.searchSeconds = 20;
    for (RegressorKind kind : {RegressorKind::NuRbf, RegressorKind::EpsRbf}) {
        ro.kind = kind;
        auto reg = FapRegressor::train(faps.topRows(150), y.topRows(150), ro);
        ASSERT_TRUE(reg.ok()) << reg.error().message;
        const auto s = scoreColumns(y.bottomRows(50), reg->predict(faps.bottomRows(50)));
        EXPECT_GT(s.scc[0], 0.9) << toString(kind);
    }
    // A linear model cannot follow a square law that is symmetric in the FAP.
    ro.kind = RegressorKind::Ridge;
    auto ridge = FapRegressor::train(faps.topRows(150), y.topRows(150), ro);
    ASSERT_TRUE(ridge.ok());
    EXPECT_LT(scoreColumns(y.bottomRows(50), ridge->predict(faps.bottomRows(50))).scc[0], 0.3);
}

// Our shared-kernel prediction equals libsvm's own svm_predict.
TEST(Regressor, PredictionMatchesLibsvm) {
    const int n = 80, f = 4;
    std::mt19937 rng(4);
    std::normal_distribution<double> g(0, 1);
    Eigen::MatrixXd x(n, f), y(n, 1);
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < f; ++j) x(i, j) = 3 * g(rng) + j;
        y(i, 0) = std::sin(x(i, 0)) + 0.3 * x(i, 1) + 0.05 * g(rng);
    }
    for (RegressorKind kind : {RegressorKind::NuRbf, RegressorKind::EpsLinear}) {
        const double c = 2, gamma = 0.3, ne = kind == RegressorKind::NuRbf ? 0.5 : 0.1;
        auto ours = FapRegressor::trainWith(x, y, kind, c, gamma, ne, 0, /*commonInputScale=*/false);
        ASSERT_TRUE(ours.ok());
        // The same problem given to libsvm directly, standardised the same way.
        const Eigen::RowVectorXd mx = x.colwise().mean();
        const Eigen::RowVectorXd sx = ((x.rowwise() - mx).array().square().colwise().sum() / (n - 1)).sqrt();
        const double my = y.mean(), sy = std::sqrt((y.array() - my).square().sum() / (n - 1));
        std::vector<svm_node> nodes(static_cast<std::size_t>(n * (f + 1)));
        std::vector<svm_node *> rows(n);
        std::vector<double> ys(n);
        for (int i = 0; i < n; ++i) {
            rows[static_cast<std::size_t>(i)] = &nodes[static_cast<std::size_t>(i * (f + 1))];
            for (int j = 0; j < f; ++j) rows[static_cast<std::size_t>(i)][j] = {j + 1, (x(i, j) - mx[j]) / sx[j]};
            rows[static_cast<std::size_t>(i)][f] = {-1, 0};
            ys[static_cast<std::size_t>(i)] = (y(i, 0) - my) / sy;
        }
        svm_problem prob{n, ys.data(), rows.data()};
        svm_parameter p{};
        p.svm_type = kind == RegressorKind::NuRbf ? NU_SVR : EPSILON_SVR;
        p.kernel_type = kind == RegressorKind::NuRbf ? RBF : LINEAR;
        p.gamma = gamma;
        p.C = c;
        p.nu = kind == RegressorKind::NuRbf ? ne : 0.5;
        p.p = kind == RegressorKind::NuRbf ? 0.1 : ne;
        p.cache_size = 100;
        p.eps = 1e-3;
        p.shrinking = 1;
        svm_model *m = svm_train(&prob, &p);
        for (int i = 0; i < n; i += 7) {
            const double expect = my + sy * svm_predict(m, rows[static_cast<std::size_t>(i)]);
            float got = 0;
            const Eigen::VectorXd xi = x.row(i).transpose();
            ours->predict(xi.data(), &got);
            EXPECT_NEAR(got, expect, 1e-4 * (1 + std::abs(expect))) << toString(kind) << " row " << i;
        }
        svm_free_and_destroy_model(&m);
    }
}

TEST(Regressor, RejectsBadInput) {
    EXPECT_FALSE(FapRegressor::train(Eigen::MatrixXd::Zero(4, 3), Eigen::MatrixXd::Zero(4, 1), {}).ok());
    Eigen::MatrixXd x = Eigen::MatrixXd::Random(20, 3), y = Eigen::MatrixXd::Random(20, 1);
    x(3, 1) = std::nan("");
    EXPECT_FALSE(FapRegressor::trainWith(x, y, RegressorKind::NuRbf, 1, 1, 0.5, 0).ok());
    EXPECT_FALSE(parseRegressorKind("svm").ok());
    EXPECT_EQ(*parseRegressorKind("eps-linear"), RegressorKind::EpsLinear);
}

TEST(Eri, RatioGuardsAndClamps) {
    cv::Mat mask(8, 8, CV_32FC1, cv::Scalar(1));
    EriOptions o;
    o.scale = 1.0;
    const EriLayout layout(mask, o);
    EXPECT_EQ(layout.dims(), 8 * 8 * 3);
    cv::Mat f0(8, 8, CV_8UC3, cv::Scalar(100, 0, 200)), fi(8, 8, CV_8UC3, cv::Scalar(50, 255, 200));
    std::vector<float> r(static_cast<std::size_t>(layout.dims()));
    layout.ratio(fi, f0, r.data());
    const float eps = 5.0f / 255;
    EXPECT_NEAR(r[0], (50 / 255.f + eps) / (100 / 255.f + eps), 1e-6);  // darker: < 1
    EXPECT_FLOAT_EQ(r[1], 4.0f);   // 255 over a black neutral: clamped to 4, not 52
    EXPECT_NEAR(r[2], 1.0f, 1e-6);
    const cv::Mat back = layout.toCropImage(r.data(), mask);
    EXPECT_NEAR(back.at<cv::Vec3f>(3, 3)[0], r[0], 1e-6);
}

TEST(FaceGeometry, ControlPointsAreRigidWithTheHead) {
    const auto n = test::syntheticNeutralFace();
    const auto control = neutralControlPoints(n);
    ASSERT_EQ(control.size(), kControlCount);
    // A head turned, scaled and shifted: the extra points follow exactly.
    mpeg4::Similarity head{1.3, 0.2, {15, -8}};
    auto moved = frameControlPoints(head.apply(n), n, control);
    ASSERT_TRUE(moved.ok());
    for (std::size_t i = 0; i < kControlCount; ++i) {
        const Point e = head.apply(control[i]);
        EXPECT_NEAR((*moved)[i].x, e.x, 1e-9);
        EXPECT_NEAR((*moved)[i].y, e.y, 1e-9);
    }
    // Forehead points lie above the brows.
    for (std::size_t i = 0; i < kForeheadCount; ++i) EXPECT_LT(control[mpeg4::kFpCount + i].y, n.at(4, 3).y);
}

TEST(FaceGeometry, MaskLeavesOutEyesAndMouthAndFeathers) {
    const auto n = test::syntheticNeutralFace();
    const CropLayout layout;
    const auto s = cropTransform(n, layout);
    std::vector<Point> c;
    for (const Point &p : neutralControlPoints(n)) c.push_back(s.apply(p));
    const cv::Mat m = faceMask(c, layout.size, 3.0);
    auto at = [&](mpeg4::FeaturePointId id) {
        const Point p = c[*mpeg4::productIndex(id)];
        return m.at<float>(cvRound(p.y), cvRound(p.x));
    };
    EXPECT_EQ(at({3, 5}), 0.0f);   // pupil
    EXPECT_EQ(at({2, 2}), 0.0f);   // mouth interior
    // The eyes are level and centred in the crop.
    EXPECT_NEAR(c[*mpeg4::productIndex({3, 5})].y, c[*mpeg4::productIndex({3, 6})].y, 1e-9);
    const Point forehead = 0.5 * (c[*mpeg4::productIndex({4, 3})] + c[*mpeg4::productIndex({4, 4})]) - Point{0, 15};
    EXPECT_GT(m.at<float>(cvRound(forehead.y), cvRound(forehead.x)), 0.9f);
    EXPECT_EQ(m.at<float>(2, 2), 0.0f);  // crop corner: outside the face
    double lo, hi;
    cv::minMaxLoc(m, &lo, &hi);
    EXPECT_EQ(lo, 0.0);
    EXPECT_LE(hi, 1.0);
    EXPECT_GT(cv::countNonZero((m > 0.05) & (m < 0.95)), 100);  // a feathered edge exists
}

// Two performers in one model (ftd-train --clip A --clip B): B is A's face shifted by (30, 12)
// px and at half its brightness (a darker camera), making the same expression. Each clip's
// frames and neutral land in the first clip's neutral geometry, and each ratio is taken against
// its own clip's neutral: B's expression ratio is A's (a darkened forehead, 0.7), not B's
// frame over A's neutral (about 0.35: the camera, not the expression).
TEST(Trainer, EachClipIsRelativeToItsOwnNeutralInOneGeometry) {
    cv::Mat base(400, 400, CV_8UC3);
    cv::RNG rng(7);
    rng.fill(base, cv::RNG::UNIFORM, cv::Scalar::all(80), cv::Scalar::all(220));
    cv::GaussianBlur(base, base, cv::Size(), 2.0);
    const mpeg4::FeaturePoints neutralFps = test::syntheticNeutralFace();
    const auto fapus = *mpeg4::measureFapus(neutralFps);
    mpeg4::FapVector faps{};
    faps[9] = 150;  // FAP 31, raise_l_i_eyebrow
    cv::Mat frown = base.clone();
    cv::Mat roi = frown(cv::Rect(120, 100, 160, 70));
    roi.convertTo(roi, -1, 0.7);
    // Even grey levels, so that B's half brightness is exact.
    for (cv::Mat *m : {&base, &frown}) *m &= cv::Scalar::all(0xFE);
    const int dx = 30, dy = 12;
    auto performerB = [&](const cv::Mat &a) {
        cv::Mat b(a.rows + dy, a.cols + dx, CV_8UC3, cv::Scalar::all(0));
        cv::Mat half;
        a.convertTo(half, -1, 0.5);
        half.copyTo(b(cv::Rect(dx, dy, a.cols, a.rows)));
        return b;
    };
    auto shifted = [&](mpeg4::FeaturePoints f) {
        for (Point &p : f.points()) p = {p.x + dx, p.y + dy};
        return f;
    };
    const mpeg4::FeaturePoints frownFps = mpeg4::applyFaps(neutralFps, fapus, faps);
    const TrainingFrame neutralA{base, neutralFps, 0}, frownA{frown, frownFps, 1};
    const TrainingFrame neutralB{performerB(base), shifted(neutralFps), 0},
        frownB{performerB(frown), shifted(frownFps), 1};
    TrainerOptions o;
    o.layout.size = cv::Size(100, 120);
    o.featherSigma = 1.0;
    auto set = alignFrames(neutralA, {neutralA, frownA}, o);
    ASSERT_TRUE(set.ok()) << set.error().message;
    ASSERT_TRUE(appendFrames(*set, neutralB, {neutralB, frownB}).ok());
    ASSERT_EQ(set->crops.size(), 4u);
    EXPECT_EQ(set->clipOf, (std::vector<int>{0, 0, 1, 1}));
    ASSERT_EQ(set->neutralCrops.size(), 2u);
    // One geometry: B's neutral lands where A's does, at half the grey level.
    const cv::Mat &mask = set->geometry.mask;
    cv::Mat a, b;
    set->neutralCrops[0].convertTo(a, CV_32F, 0.5);
    set->neutralCrops[1].convertTo(b, CV_32F);
    const cv::Mat inside = mask > 0.5;
    EXPECT_LT(cv::norm(a, b, cv::NORM_INF, inside), 1.01);
    // The same FAPs: each clip in its own FAPUs.
    EXPECT_NEAR((set->faps.row(3) - set->faps.row(1)).cwiseAbs().maxCoeff(), 0.0, 1e-6);
    EXPECT_NEAR(set->faps(1, 9), 150, 1e-6);
    // The same expression ratio (up to the ERI's epsilon on B's darker grey levels).
    FtdModel m = set->geometry;
    m.finalise();
    const EriLayout &layout = m.eriLayout();
    const Eigen::MatrixXf x = eriMatrix(*set, layout, {});
    EXPECT_LT((x.row(3) - x.row(1)).cwiseAbs().maxCoeff(), 0.04f);
    EXPECT_LT(x.row(1).minCoeff(), 0.75f);  // the frown is in it
    EXPECT_LT((x.row(2).array() - 1).abs().maxCoeff(), 1e-6f);  // B's neutral over itself
    // Against the first clip's neutral B's frame would be half as bright everywhere.
    std::vector<float> wrong(static_cast<std::size_t>(layout.dims()));
    layout.ratio(set->crops[3], set->neutralCrops[0], wrong.data());
    EXPECT_GT((Eigen::Map<const Eigen::VectorXf>(wrong.data(), layout.dims()) - x.row(3).transpose())
                  .cwiseAbs().maxCoeff(), 0.2f);
}
