#include "core/ftd/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/head_pose.hpp"

namespace ftd::texture {

Result<AlignedSet> alignFrames(const TrainingFrame &neutral, const std::vector<TrainingFrame> &frames,
                               const TrainerOptions &o) {
    auto fapus = mpeg4::measureFapus(neutral.fps);
    if (!fapus) return fapus.error();
    AlignedSet set;
    FtdModel &g = set.geometry;
    g.layout = o.layout;
    g.eri = o.eri;
    const mpeg4::Similarity toCrop = cropTransform(neutral.fps, o.layout);
    for (const Point &p : neutralControlPoints(neutral.fps)) g.neutralControl.push_back(toCrop.apply(p));
    auto tris = geometry::delaunay(g.neutralControl);
    if (!tris) return tris.error();
    g.triangles = std::move(*tris);
    g.mask = faceMask(g.neutralControl, o.layout.size, o.featherSigma);
    g.finalise();
    auto r = appendFrames(set, neutral, frames);
    if (!r) return r.error();
    g.neutralCrop = set.neutralCrops.front();
    return set;
}

Result<void> appendFrames(AlignedSet &set, const TrainingFrame &neutral,
                          const std::vector<TrainingFrame> &frames) {
    auto fapus = mpeg4::measureFapus(neutral.fps);
    if (!fapus) return fapus.error();
    const FtdModel &g = set.geometry;
    const std::vector<Point> neutralControl = neutralControlPoints(neutral.fps);
    const mpeg4::Similarity toCrop = cropTransform(neutral.fps, g.layout);
    const geometry::PiecewiseAffineWarp warp(g.neutralControl, g.triangles, g.layout.size);
    const int clip = static_cast<int>(set.neutralCrops.size());
    set.neutralCrops.push_back(warp.apply(neutral.image, neutralControl));

    std::vector<double> rows;
    for (const TrainingFrame &f : frames) {
        auto control = frameControlPoints(f.fps, neutral.fps, neutralControl);
        if (!control) continue;
        auto posed = mpeg4::removePose(f.fps, neutral.fps);
        if (!posed) continue;
        const mpeg4::FapVector v = mpeg4::extractFaps(posed->points, neutral.fps, *fapus);
        // The frame's shape with pose removed, in this clip's crop: shows the expression on
        // the contact sheets, and folds in it are the warp's.
        std::vector<Point> shape;
        for (const Point &p : *control) shape.push_back(toCrop.apply(posed->toNeutral.apply(p)));
        std::vector<Point> neutralShape;
        for (const Point &p : neutralControl) neutralShape.push_back(toCrop.apply(p));
        if (!geometry::flippedTriangles(g.triangles, neutralShape, shape).empty()) ++set.framesWithFlips;
        set.crops.push_back(warp.apply(f.image, *control));
        set.cropShapes.push_back(std::move(shape));
        set.frameIndex.push_back(f.index);
        set.clipOf.push_back(clip);
        rows.insert(rows.end(), v.begin(), v.end());
    }
    const Eigen::Index add = static_cast<Eigen::Index>(rows.size() / mpeg4::kProductFapCount);
    const Eigen::Index old = set.faps.rows();
    Eigen::MatrixXd faps(old + add, static_cast<Eigen::Index>(mpeg4::kProductFapCount));
    if (old) faps.topRows(old) = set.faps;
    faps.bottomRows(add) = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        rows.data(), add, static_cast<Eigen::Index>(mpeg4::kProductFapCount));
    set.faps = std::move(faps);
    return {};
}

Eigen::MatrixXf eriMatrix(const AlignedSet &set, const EriLayout &layout, const std::vector<int> &rows) {
    const int n = rows.empty() ? static_cast<int>(set.crops.size()) : static_cast<int>(rows.size());
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> x(n, layout.dims());
    for (int i = 0; i < n; ++i) {
        const int r = rows.empty() ? i : rows[static_cast<std::size_t>(i)];
        const auto rr = static_cast<std::size_t>(r);
        layout.ratio(set.crops[rr], set.neutralCrops[static_cast<std::size_t>(set.clipOf[rr])], x.row(i).data());
    }
    return x;
}

namespace {

// The paper's steps 4-5 on one set of ERI vectors (rows of x): the eigenERI space and the SVR
// bank from the FAPs (rows of f) to its coefficients.
Result<void> fitSpace(const Eigen::MatrixXf &x, const Eigen::MatrixXd &f, const PcaOptions &po,
                      const RegressorOptions &ro, Pca &pca, FapRegressor &bank, RegressorSearch *search) {
    auto p = fitPca(x, po);
    if (!p) return p.error();
    pca = std::move(*p);
    // Targets: each training ERI's coefficients.
    const Eigen::MatrixXf xc = x.rowwise() - pca.mean.transpose();
    const Eigen::MatrixXd y = (xc * pca.basis).cast<double>();
    auto reg = FapRegressor::train(f, y, ro, search);
    if (!reg) return reg.error();
    bank = std::move(*reg);
    return {};
}

std::vector<int> allRows(const AlignedSet &set, const std::vector<int> &rows) {
    if (!rows.empty()) return rows;
    std::vector<int> out;
    for (int i = 0; i < static_cast<int>(set.crops.size()); ++i) out.push_back(i);
    return out;
}

Result<void> enoughRows(const std::vector<int> &rows) {
    if (rows.size() >= 10) return {};
    return makeError(ErrorCode::InvalidArgument,
                     "training needs at least 10 frames with a face, got " + std::to_string(rows.size()));
}

}  // namespace

Result<FtdModel> trainModel(const AlignedSet &set, const std::vector<int> &rowsIn,
                            const TrainerOptions &o, TrainReport *report) {
    if (o.regions == RegionLayout::Local) {
        FtdModel g = set.geometry;
        g.eri = o.eri;
        g.finalise();
        const double es = controlEyeDistance(g.neutralControl);
        const auto masks = regionMasks(g.neutralControl, g.layout.size, g.eriLayout().size(), o.regionFeather * es);
        std::vector<RegionModel> regions;
        for (std::size_t i = 0; i < masks.size(); ++i) {
            RegionModel r;
            r.name = localRegions()[i].name;
            r.faps = localRegions()[i].faps;
            if (o.regionAllFaps) {
                r.faps.clear();
                for (int f = 0; f < static_cast<int>(mpeg4::kProductFapCount); ++f) r.faps.push_back(f);
            }
            r.weight = masks[i];
            regions.push_back(std::move(r));
        }
        return trainRegions(set, rowsIn, o, std::move(regions), report);
    }
    const auto start = std::chrono::steady_clock::now();
    const std::vector<int> rows = allRows(set, rowsIn);
    if (auto ok = enoughRows(rows); !ok) return ok.error();
    FtdModel m = set.geometry;
    m.eri = o.eri;
    m.finalise();
    const Eigen::MatrixXf x = eriMatrix(set, m.eriLayout(), rows);
    Eigen::MatrixXd f(static_cast<Eigen::Index>(rows.size()), set.faps.cols());
    for (std::size_t i = 0; i < rows.size(); ++i) f.row(static_cast<Eigen::Index>(i)) = set.faps.row(rows[i]);
    RegressorSearch search;
    if (auto r = fitSpace(x, f, o.pca, o.regressor, m.pca, m.regressor, &search); !r) return r.error();
    if (report) {
        report->frames = static_cast<int>(rows.size());
        report->components = m.pca.components();
        report->variance = m.pca.keptShare();
        report->search = search;
        report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return m;
}

Result<FtdModel> trainRegions(const AlignedSet &set, const std::vector<int> &rowsIn, const TrainerOptions &o,
                              std::vector<RegionModel> regions, TrainReport *report) {
    const auto start = std::chrono::steady_clock::now();
    const std::vector<int> rows = allRows(set, rowsIn);
    if (auto ok = enoughRows(rows); !ok) return ok.error();
    if (regions.empty()) return makeError(ErrorCode::InvalidArgument, "a localised model needs at least one region");
    FtdModel m = set.geometry;
    m.eri = o.eri;
    m.finalise();
    for (const RegionModel &r : regions) {
        if (r.weight.size() != m.eriLayout().size() || r.weight.type() != CV_32FC1 || r.faps.empty()) {
            return makeError(ErrorCode::InvalidArgument, "region " + r.name + ": needs FAPs and a CV_32FC1 weight at ERI resolution");
        }
    }
    m.regions = std::move(regions);
    m.finalise();  // the regions' entries (their eigenERIs come next)
    const Eigen::MatrixXf x = eriMatrix(set, m.eriLayout(), rows);
    PcaOptions po = o.pca;
    if (o.regionMaxComponents > 0) po.maxComponents = po.maxComponents > 0 ? std::min(po.maxComponents, o.regionMaxComponents) : o.regionMaxComponents;
    RegressorOptions ro = o.regressor;
    ro.searchSeconds /= static_cast<double>(m.regions.size());
    std::vector<RegressorSearch> searches;
    for (RegionModel &r : m.regions) {
        // This region's share of each ERI and this region's FAPs only.
        Eigen::MatrixXf xr(x.rows(), static_cast<Eigen::Index>(r.entries.size()));
        for (std::size_t j = 0; j < r.entries.size(); ++j) {
            xr.col(static_cast<Eigen::Index>(j)) = r.entryWeight[j] * x.col(r.entries[j]);
        }
        Eigen::MatrixXd f(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(r.faps.size()));
        for (std::size_t i = 0; i < rows.size(); ++i) {
            for (std::size_t j = 0; j < r.faps.size(); ++j) {
                f(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = set.faps(rows[i], r.faps[j]);
            }
        }
        RegressorSearch search;
        if (auto ok = fitSpace(xr, f, po, ro, r.pca, r.regressor, &search); !ok) {
            return makeError(ok.error().code, "region " + r.name + ": " + ok.error().message);
        }
        searches.push_back(search);
    }
    m.finalise();
    if (report) {
        report->frames = static_cast<int>(rows.size());
        report->components = m.pca.components();
        report->variance = m.pca.keptShare();
        report->search = searches.front();
        report->search.cvMse = report->search.cvScc = 0;
        for (const RegressorSearch &s : searches) {
            report->search.cvMse += s.cvMse / static_cast<double>(searches.size());
            report->search.cvScc += s.cvScc / static_cast<double>(searches.size());
        }
        report->regionSearch = searches;
        report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return m;
}

cv::Mat applyRatio(const cv::Mat &neutralCrop, const cv::Mat &ratio) {
    cv::Mat f, r = ratio, out;
    neutralCrop.convertTo(f, CV_32F);
    if (r.channels() == 1 && f.channels() == 3) cv::cvtColor(r, r, cv::COLOR_GRAY2BGR);
    cv::multiply(f, r, f);
    f.convertTo(out, CV_8U);  // saturates to [0,255]
    return out;
}

double maskedPsnr(const cv::Mat &a, const cv::Mat &b, const cv::Mat &mask) {
    cv::Mat fa, fb;
    a.convertTo(fa, CV_32F);
    b.convertTo(fb, CV_32F);
    cv::Mat d = fa - fb;
    d = d.mul(d);
    const cv::Mat m = mask > 0.5;
    const double n = cv::countNonZero(m) * a.channels();
    if (n == 0) return 0;
    const cv::Scalar s = cv::sum(d.setTo(cv::Scalar::all(0), ~m));
    const double mse = (s[0] + s[1] + s[2] + s[3]) / n;
    return mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99.0;
}

double maskedSsim(const cv::Mat &a, const cv::Mat &b, const cv::Mat &mask) {
    cv::Mat ga = a, gb = b;
    if (a.channels() == 3) cv::cvtColor(a, ga, cv::COLOR_BGR2GRAY);
    if (b.channels() == 3) cv::cvtColor(b, gb, cv::COLOR_BGR2GRAY);
    cv::Mat x, y;
    ga.convertTo(x, CV_32F);
    gb.convertTo(y, CV_32F);
    const double c1 = std::pow(0.01 * 255, 2), c2 = std::pow(0.03 * 255, 2);
    auto blur = [](const cv::Mat &m) {
        cv::Mat o;
        cv::GaussianBlur(m, o, cv::Size(11, 11), 1.5);
        return o;
    };
    const cv::Mat mx = blur(x), my = blur(y);
    const cv::Mat sxx = blur(x.mul(x)) - mx.mul(mx), syy = blur(y.mul(y)) - my.mul(my),
                  sxy = blur(x.mul(y)) - mx.mul(my);
    cv::Mat num = (2 * mx.mul(my) + c1).mul(2 * sxy + c2);
    cv::Mat den = (mx.mul(mx) + my.mul(my) + c1).mul(sxx + syy + c2);
    cv::Mat s;
    cv::divide(num, den, s);
    const cv::Mat m = mask > 0.5;
    const int n = cv::countNonZero(m);
    return n ? cv::sum(s.setTo(0, ~m))[0] / n : 0.0;
}

}  // namespace ftd::texture
