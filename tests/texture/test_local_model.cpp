// Localised FTD models (core/ftd/regions.hpp): the masks, the FAP subsets, the training, the file.
#include <gtest/gtest.h>

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <random>

#include <opencv2/imgproc.hpp>

#include "core/ftd/model.hpp"
#include "core/ftd/regions.hpp"
#include "core/ftd/trainer.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/synth/ratio_transfer.hpp"
#include "tests/support/synthetic_face.hpp"
#include "tests/support/synthetic_model.hpp"

using namespace ftd;
using namespace ftd::texture;

namespace {

// A face whose forehead darkens with FAP 31 (raise_l_i_eyebrow) and whose chin darkens with
// FAP 51 (lower_t_midlip_o), each on its own rhythm.
AlignedSet twoTextureSet(const TrainerOptions &o, int frames = 48) {
    cv::Mat base(400, 400, CV_8UC3);
    cv::RNG rng(11);
    rng.fill(base, cv::RNG::UNIFORM, cv::Scalar::all(60), cv::Scalar::all(200));
    cv::GaussianBlur(base, base, cv::Size(), 2.0);
    TrainingFrame neutral{base, test::syntheticNeutralFace(), 0};
    const auto fapus = *mpeg4::measureFapus(neutral.fps);
    std::vector<TrainingFrame> all{neutral};
    for (int i = 1; i < frames; ++i) {
        mpeg4::FapVector f{};
        const double a = std::sin(0.3 * i), b = std::cos(0.71 * i);
        f[*mpeg4::productFapIndex(31)] = 200 * a;
        f[*mpeg4::productFapIndex(51)] = 60 * b;
        cv::Mat img = base.clone();
        cv::Mat brow = img(cv::Rect(120, 100, 160, 70)), chin = img(cv::Rect(165, 300, 70, 28));
        brow.convertTo(brow, -1, 1.0 - 0.3 * std::max(0.0, a));
        chin.convertTo(chin, -1, 1.0 - 0.3 * std::max(0.0, b));
        all.push_back({img, mpeg4::applyFaps(neutral.fps, fapus, f), i});
    }
    return *alignFrames(neutral, all, o);
}

TrainerOptions ridgeOptions() {
    TrainerOptions o = test::smallTrainerOptions();
    o.regressor.kind = RegressorKind::Ridge;  // closed form: the same fit whatever the clock says
    o.regressor.searchSeconds = 60;
    return o;
}

const FtdModel &localModel() {
    static const FtdModel m = [] {
        TrainerOptions o = test::smallTrainerOptions();
        o.regions = RegionLayout::Local;
        auto r = trainModel(twoTextureSet(o), {}, o);
        EXPECT_TRUE(r.ok()) << r.error().message;
        r->metadataJson = R"({"tool":"test","regions":"local"})";
        return std::move(*r);
    }();
    return m;
}

std::vector<int> positions(std::initializer_list<int> fapIds) {
    std::vector<int> out;
    for (int id : fapIds) out.push_back(static_cast<int>(*mpeg4::productFapIndex(id)));
    return out;
}

std::string errorOf(const std::string &b) {
    auto r = parseModel(b, "bad-local.ftd");
    EXPECT_FALSE(r.ok());
    if (r.ok()) return "";
    EXPECT_EQ(r.error().code, ErrorCode::ParseError);
    EXPECT_NE(r.error().message.find("bad-local.ftd"), std::string::npos) << r.error().message;
    return r.error().message;
}

}  // namespace

TEST(LocalModel, RegionsAreDrivenByTheFapsOfTheirMpeg4Groups) {
    const auto &r = localRegions();
    ASSERT_EQ(r.size(), 4u);
    EXPECT_EQ(r[0].name, "forehead");
    EXPECT_EQ(r[0].faps, positions({19, 20, 21, 22, 31, 32, 33, 34, 35, 36, 37, 38}));
    EXPECT_EQ(r[1].name, "eyes");
    EXPECT_EQ(r[1].faps, positions({19, 20, 21, 22, 31, 32, 33, 34, 35, 36, 37, 38, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60}));
    EXPECT_EQ(r[2].name, "cheeks");
    EXPECT_EQ(r[2].faps, positions({3, 4, 5, 15, 18, 19, 20, 21, 22, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64}));
    EXPECT_EQ(r[3].name, "mouth");
    EXPECT_EQ(r[3].faps, positions({3, 4, 5, 15, 18, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60, 61, 62, 63, 64}));
    EXPECT_EQ(parseRegionLayout("local").value(), RegionLayout::Local);
    EXPECT_EQ(parseRegionLayout("global").value(), RegionLayout::Global);
    EXPECT_EQ(parseRegionLayout("regional").error().message, "expected 'global' or 'local', got 'regional'");
}

TEST(LocalModel, MasksArePartitionOfUnityAndCoverTheirRegions) {
    const CropLayout layout;
    const auto n = test::syntheticNeutralFace();
    const mpeg4::Similarity toCrop = cropTransform(n, layout);
    std::vector<Point> c;
    for (const Point &p : neutralControlPoints(n)) c.push_back(toCrop.apply(p));
    const cv::Size eri(100, 120);
    const auto masks = regionMasks(c, layout.size, eri, 0.1 * controlEyeDistance(c));
    ASSERT_EQ(masks.size(), 4u);
    cv::Mat sum = cv::Mat::zeros(eri, CV_32FC1);
    for (const cv::Mat &m : masks) {
        ASSERT_EQ(m.size(), eri);
        ASSERT_EQ(m.type(), CV_32FC1);
        double lo = 0, hi = 0;
        cv::minMaxLoc(m, &lo, &hi);
        EXPECT_GE(lo, 0.0);
        EXPECT_LE(hi, 1.0 + 1e-6);
        EXPECT_EQ(hi, 1.0) << "each region has a core of its own";
        // No weight between 0 and the 1% the masks drop.
        EXPECT_EQ(cv::countNonZero((m > 0) & (m < 0.5f * kRegionMinWeight)), 0);
        sum += m;
    }
    double lo = 0, hi = 0;
    cv::minMaxLoc(sum, &lo, &hi);
    EXPECT_NEAR(lo, 1.0, 1e-6);
    EXPECT_NEAR(hi, 1.0, 1e-6);
    // Each region's own landmarks sit in its core, at ERI resolution (half the crop).
    auto at = [&](int region, mpeg4::FeaturePointId id) {
        const Point p = c[*mpeg4::productIndex(id)];
        return masks[static_cast<std::size_t>(region)].at<float>(cvRound(p.y / 2), cvRound(p.x / 2));
    };
    EXPECT_GT(at(0, {4, 3}), 0.5f);   // a brow: forehead
    EXPECT_GT(at(1, {3, 5}), 0.9f);   // a pupil: eyes
    EXPECT_GT(at(2, {9, 1}), 0.5f);   // a nostril: cheeks (nose and nasolabial)
    EXPECT_GT(at(3, {2, 1}), 0.9f);   // the chin: mouth
    const Point top = c[mpeg4::kFpCount + 7];  // the upper forehead row
    EXPECT_EQ(masks[0].at<float>(cvRound(top.y / 2), cvRound(top.x / 2)), 1.0f);
}

TEST(LocalModel, ARegionsBankSeesOnlyItsFaps) {
    const FtdModel &m = localModel();
    ASSERT_TRUE(m.localised());
    ASSERT_EQ(m.regions.size(), 4u);
    int k = 0;
    for (const RegionModel &r : m.regions) {
        EXPECT_EQ(r.regressor.inputs(), static_cast<int>(r.faps.size())) << r.name;
        EXPECT_EQ(r.offset, k);
        k += r.pca.components();
    }
    EXPECT_EQ(m.pca.components(), k);
    std::mt19937 rng(3);
    std::normal_distribution<double> g(0, 150);
    for (std::size_t ri = 0; ri < m.regions.size(); ++ri) {
        const RegionModel &r = m.regions[ri];
        for (int t = 0; t < 5; ++t) {
            mpeg4::FapVector a, b;
            for (double &v : a) v = g(rng);
            b = a;
            // Everything but this region's FAPs changed: its coefficients must not move.
            for (std::size_t i = 0; i < b.size(); ++i) {
                if (std::find(r.faps.begin(), r.faps.end(), static_cast<int>(i)) == r.faps.end()) b[i] = g(rng);
            }
            std::vector<float> ca(static_cast<std::size_t>(k)), cb(ca.size());
            m.predictCoefficients(a, ca.data());
            m.predictCoefficients(b, cb.data());
            for (int j = r.offset; j < r.offset + r.pca.components(); ++j) {
                EXPECT_EQ(ca[static_cast<std::size_t>(j)], cb[static_cast<std::size_t>(j)]) << r.name << " component " << j;
            }
        }
    }
    // And they do move with its own: the forehead follows FAP 31, the mouth FAP 51.
    mpeg4::FapVector rest{}, brow{}, lip{};
    brow[*mpeg4::productFapIndex(31)] = 200;
    lip[*mpeg4::productFapIndex(51)] = 60;
    std::vector<float> c0(static_cast<std::size_t>(k)), c1(c0.size()), c2(c0.size());
    m.predictCoefficients(rest, c0.data());
    m.predictCoefficients(brow, c1.data());
    m.predictCoefficients(lip, c2.data());
    const RegionModel &fh = m.regions[0], &mo = m.regions[3];
    EXPECT_GT(std::abs(c1[static_cast<std::size_t>(fh.offset)] - c0[static_cast<std::size_t>(fh.offset)]), 0.1f);
    EXPECT_GT(std::abs(c2[static_cast<std::size_t>(mo.offset)] - c0[static_cast<std::size_t>(mo.offset)]), 0.1f);
}

TEST(LocalModel, TheBlendedRatioFollowsEachRegionsTexture) {
    const FtdModel &m = localModel();
    mpeg4::FapVector rest{}, brow{}, lip{};
    brow[*mpeg4::productFapIndex(31)] = 200;
    lip[*mpeg4::productFapIndex(51)] = 60;
    const cv::Mat r0 = m.predictRatio(rest), r1 = m.predictRatio(brow), r2 = m.predictRatio(lip);
    const Point b = m.neutralControl[*mpeg4::productIndex({4, 3})];
    const Point chin = m.neutralControl[*mpeg4::productIndex({2, 10})];
    auto g = [](const cv::Mat &r, Point p, int dy) { return r.at<cv::Vec3f>(cvRound(p.y) + dy, cvRound(p.x))[1]; };
    EXPECT_LT(g(r1, b, -6), g(r0, b, -6) - 0.1f);        // the raised brow darkens the forehead
    EXPECT_NEAR(g(r1, chin, 0), g(r0, chin, 0), 0.02f);  // and not the chin
    EXPECT_LT(g(r2, chin, 0), g(r0, chin, 0) - 0.1f);    // the lowered lip darkens the chin
    EXPECT_NEAR(g(r2, b, -6), g(r0, b, -6), 0.02f);      // and not the forehead
    // The oracle's projection of a training ratio reconstructs it closely.
    TrainerOptions o = test::smallTrainerOptions();
    const AlignedSet set = twoTextureSet(o);
    const Eigen::MatrixXf x = eriMatrix(set, m.eriLayout(), {5});
    const Eigen::VectorXf v = x.row(0).transpose();
    std::vector<float> c(static_cast<std::size_t>(m.pca.components()));
    m.projectCoefficients(v.data(), c.data());
    std::vector<float> back(static_cast<std::size_t>(v.size()));
    m.pca.reconstruct(c.data(), back.data());
    EXPECT_LT((Eigen::Map<const Eigen::VectorXf>(back.data(), v.size()) - v).cwiseAbs().maxCoeff(), 0.05f);
}

TEST(LocalModel, OneRegionOverEverythingIsTheGlobalModel) {
    const TrainerOptions o = ridgeOptions();
    const AlignedSet set = twoTextureSet(o);
    auto global = trainModel(set, {}, o);
    ASSERT_TRUE(global.ok()) << global.error().message;
    FtdModel g = set.geometry;
    g.finalise();
    RegionModel whole;
    whole.name = "face";
    for (int i = 0; i < static_cast<int>(mpeg4::kProductFapCount); ++i) whole.faps.push_back(i);
    whole.weight = cv::Mat::ones(g.eriLayout().size(), CV_32FC1);
    auto local = trainRegions(set, {}, o, {whole});
    ASSERT_TRUE(local.ok()) << local.error().message;
    ASSERT_EQ(local->pca.components(), global->pca.components());
    EXPECT_EQ((local->pca.mean - global->pca.mean).cwiseAbs().maxCoeff(), 0.0f);
    EXPECT_EQ((local->pca.basis - global->pca.basis).cwiseAbs().maxCoeff(), 0.0f);
    std::mt19937 rng(9);
    std::normal_distribution<double> n(0, 120);
    for (int t = 0; t < 8; ++t) {
        mpeg4::FapVector f;
        for (double &v : f) v = n(rng);
        EXPECT_LT(cv::norm(local->predictRatio(f), global->predictRatio(f), cv::NORM_INF), 1e-5);
    }
}

TEST(LocalModel, FileRoundTripAndVersions) {
    const FtdModel &m = localModel();
    const std::string b = serialiseModel(m);
    std::uint32_t version = 0;
    std::memcpy(&version, b.data() + 8, 4);
    EXPECT_EQ(version, 2u);
    auto back = parseModel(b, "local.ftd");
    ASSERT_TRUE(back.ok()) << back.error().message;
    EXPECT_EQ(serialiseModel(*back), b);
    ASSERT_EQ(back->regions.size(), m.regions.size());
    for (std::size_t i = 0; i < m.regions.size(); ++i) {
        EXPECT_EQ(back->regions[i].name, m.regions[i].name);
        EXPECT_EQ(back->regions[i].faps, m.regions[i].faps);
        EXPECT_EQ(back->regions[i].offset, m.regions[i].offset);
    }
    std::mt19937 rng(5);
    std::normal_distribution<double> g(0, 100);
    for (int t = 0; t < 6; ++t) {
        mpeg4::FapVector f;
        for (double &v : f) v = g(rng);
        EXPECT_EQ(cv::norm(m.predictRatio(f), back->predictRatio(f), cv::NORM_INF), 0.0);
    }
    // A global model is still written as version 1, which builds from before localised
    // models read.
    const std::string gb = serialiseModel(test::syntheticModel());
    std::memcpy(&version, gb.data() + 8, 4);
    EXPECT_EQ(version, 1u);
    EXPECT_TRUE(parseModel(gb, "global.ftd").ok());
    // What a build that reads version 1 only says of a localised file (its check, verbatim).
    std::string w = b;
    w[8] = 3;
    EXPECT_NE(errorOf(w).find("format version 3, this build reads versions 1 to 2"), std::string::npos);
}

TEST(LocalModel, BadRegionsAreRefusedNamingTheFileAndTheRegion) {
    const FtdModel &m = localModel();
    {
        FtdModel bad = m;
        bad.regions[1].weight = bad.regions[1].weight * 0.5;
        EXPECT_NE(errorOf(serialiseModel(bad)).find("do not sum to 1"), std::string::npos);
    }
    {
        FtdModel bad = m;
        bad.regions[2].faps.pop_back();  // its bank has one input more than its FAPs
        EXPECT_NE(errorOf(serialiseModel(bad)).find("region cheeks: SVR bank 23->"), std::string::npos);
    }
    {
        FtdModel bad = m;
        std::swap(bad.regions[0].faps[0], bad.regions[0].faps[1]);
        EXPECT_NE(errorOf(serialiseModel(bad)).find("region forehead: FAP position"), std::string::npos);
    }
    {
        FtdModel bad = m;
        bad.regions[3].weight = cv::Mat::ones(5, 5, CV_32FC1);
        EXPECT_NE(errorOf(serialiseModel(bad)).find("region mouth: weight size"), std::string::npos);
    }
    {
        // A version-2 header over a global model's payload: the region count is the PCA's bytes.
        const std::string global = serialiseModel(test::syntheticModel()).substr(24);
        EXPECT_NE(errorOf(wrapModelPayload(global, 2)).find("region count"), std::string::npos);
    }
    // Every byte of the payload in turn set to 0xff behind a valid checksum: never a crash.
    const std::string b = serialiseModel(m);
    for (std::size_t i = 24; i < b.size(); i += b.size() / 500) {
        std::string c = b;
        c[i] = static_cast<char>(0xff);
        const auto sum = static_cast<std::uint32_t>(
            ::crc32(0L, reinterpret_cast<const Bytef *>(c.data() + 24), static_cast<uInt>(c.size() - 24)));
        std::memcpy(&c[20], &sum, 4);
        auto r = parseModel(c, "fuzz.ftd");
        if (r.ok()) {
            std::vector<float> k(static_cast<std::size_t>(r->pca.components()));
            r->predictCoefficients(mpeg4::FapVector{}, k.data());
        }
    }
}

TEST(LocalModel, TransfersToAnotherFaceAndRestIsOne) {
    const FtdModel &m = localModel();
    auto t = synth::RatioTransfer::create(m, synth::TransferOptions{});
    ASSERT_TRUE(t.ok()) << t.error().message;
    EXPECT_EQ(t->components(), m.pca.components());
    std::vector<float> c(static_cast<std::size_t>(m.pca.components()));
    m.predictCoefficients(mpeg4::FapVector{}, c.data());
    cv::Mat r;
    t->ratio(c.data(), r);
    EXPECT_LT(cv::norm(r, cv::Mat(r.size(), r.type(), cv::Scalar::all(1.0)), cv::NORM_INF), 1e-5);
}
