// ftd-eval: trains on part of a performer clip, predicts the held-out frames, and reports how
// good the FTD model is (the paper's Fig. 5, self-reenactment quality, a contact sheet).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "core/ftd/trainer.hpp"
#include "drivers/files/file_io.hpp"
#include "common/cli/cli.hpp"
#include "tools/common/follow_report.hpp"
#include "tools/common/performer_clip.hpp"
#include "common/plot/plot.hpp"
#include "tools/common/train_options.hpp"

using namespace ftd;
using nlohmann::json;
using texture::RegressorKind;

namespace {

const std::vector<RegressorKind> kVariants = {RegressorKind::EpsLinear, RegressorKind::EpsRbf,
                                              RegressorKind::NuLinear, RegressorKind::NuRbf,
                                              RegressorKind::Ridge};

struct Split {
    std::vector<int> train, test;
};

std::vector<Split> makeSplits(const std::string &protocol, int n, int neutralRow) {
    std::vector<Split> out;
    if (protocol == "block") {
        for (int f = 0; f < 5; ++f) {
            Split s;
            const int b = f * n / 5, e = (f + 1) * n / 5;
            for (int i = 0; i < n; ++i) ((i >= b && i < e && i != neutralRow) ? s.test : s.train).push_back(i);
            out.push_back(s);
        }
    } else {
        const int every = std::stoi(protocol.substr(6));
        Split s;
        for (int i = 0; i < n; ++i) ((i % every == every / 2 && i != neutralRow) ? s.test : s.train).push_back(i);
        out.push_back(s);
    }
    return out;
}

struct Quality {
    double psnr = 0, ssim = 0, psnrBrow = 0, ssimBrow = 0, psnrCheek = 0, ssimCheek = 0;
    int n = 0;
    void add(const cv::Mat &truth, const cv::Mat &img, const cv::Mat &mask, const cv::Mat &brow,
             const cv::Mat &cheek) {
        psnr += texture::maskedPsnr(truth, img, mask);
        ssim += texture::maskedSsim(truth, img, mask);
        psnrBrow += texture::maskedPsnr(truth, img, brow);
        ssimBrow += texture::maskedSsim(truth, img, brow);
        psnrCheek += texture::maskedPsnr(truth, img, cheek);
        ssimCheek += texture::maskedSsim(truth, img, cheek);
        ++n;
    }
    json toJson() const {
        const double k = n ? 1.0 / n : 0;
        return {{"psnr", psnr * k}, {"ssim", ssim * k},
                {"brow_forehead", {{"psnr", psnrBrow * k}, {"ssim", ssimBrow * k}}},
                {"cheek_nasolabial", {{"psnr", psnrCheek * k}, {"ssim", ssimCheek * k}}}};
    }
};

// A ratio's deviation from 1 (an ERI vector's worth, 0 off the ERI support) as a grey image at
// ERI resolution: mid-grey is 1, +-0.25 spans black to white.
cv::Mat showDeviation(const texture::EriLayout &l, const Eigen::VectorXf &dev) {
    const Eigen::VectorXf zero = Eigen::VectorXf::Zero(l.dims());
    cv::Mat img = l.toImage(dev.data()) - l.toImage(zero.data()), out;
    if (img.channels() == 3) cv::cvtColor(img, img, cv::COLOR_BGR2GRAY);
    img.convertTo(out, CV_8U, 255 * 2.0, 128);
    return out;
}

// regions.png of a localised evaluation: the region masks over the neutral, then per frame the
// frame, each region's predicted share of the ratio's deviation from 1, their blend (the
// model's ratio) and the true ratio.
cv::Mat regionSheet(const texture::FtdModel &shape, const std::vector<cv::Mat> &frames,
                    const std::vector<const texture::FtdModel *> &models, const std::vector<std::vector<float>> &coefficients,
                    const std::vector<Eigen::VectorXf> &truth, const std::vector<std::string> &labels) {
    const texture::EriLayout &l = shape.eriLayout();
    std::vector<std::string> titles{"frame"};
    std::vector<cv::Mat> maskRow{shape.neutralCrop};
    cv::Mat sum = cv::Mat::zeros(l.size(), CV_32FC1);
    for (const texture::RegionModel &r : shape.regions) {
        titles.push_back(r.name);
        maskRow.push_back(r.weight);
        sum += r.weight;
    }
    titles.push_back("blend (model)");
    titles.push_back("true ratio");
    cv::Mat support = l.mask() > 0.02f, sumShown;
    sum.convertTo(sumShown, CV_8U, 255);
    sumShown.setTo(0, ~support);  // the sum over the ERI support (white: 1)
    maskRow.push_back(sumShown);
    std::vector<std::vector<cv::Mat>> rows{maskRow};
    std::vector<std::string> rowLabels{"masks (sum)"};
    for (std::size_t f = 0; f < frames.size(); ++f) {
        const texture::FtdModel &m = *models[f];
        std::vector<cv::Mat> row{frames[f]};
        Eigen::VectorXf blend = Eigen::VectorXf::Zero(l.dims());
        for (const texture::RegionModel &r : m.regions) {
            Eigen::VectorXf y(r.pca.mean.size()), dev = Eigen::VectorXf::Zero(l.dims());
            r.pca.reconstruct(coefficients[f].data() + r.offset, y.data());
            for (std::size_t i = 0; i < r.entries.size(); ++i) dev[r.entries[i]] = y[static_cast<Eigen::Index>(i)] - r.entryWeight[i];
            blend += dev;
            row.push_back(showDeviation(l, dev));
        }
        row.push_back(showDeviation(l, blend));
        row.push_back(showDeviation(l, truth[f].array() - 1.0f));
        rows.push_back(std::move(row));
        rowLabels.push_back(labels[f]);
    }
    return tools::contactSheet(rows, titles, rowLabels, shape.layout.size);
}

int fail(const std::string &msg, int code = 1) {
    std::cerr << "ftd-eval: " << msg << "\n";
    return code;
}

// --follow PERFORMER AVATAR: the follow report of a recorded run (ftd-puppet --video, or any
// avatar video made from the performer's), frame by frame from the start of both.
int runFollow(const cli::Parser &args) {
    const auto &pos = args.positionals();
    if (pos.size() != 2) return fail("--follow takes two videos: PERFORMER AVATAR (see --help)", 2);
    if (!args.has("report")) return fail("--follow needs --report DIR", 2);
    cv::VideoCapture performer(pos[0]), avatar(pos[1]);
    if (!performer.isOpened()) return fail(pos[0] + ": cannot open as a video");
    if (!avatar.isOpened()) return fail(pos[1] + ": cannot open as a video");
    auto lm = tools::openLandmarker(args.get("landmarks"));
    if (!lm) return fail(lm.error().message);
    tools::FaceMeter pm(*lm, {1.0, 2.0}), am(*lm, {1.0, 0.5, 2.0});
    tools::FollowRecorder rec(pm, am);
    const long total = std::min(static_cast<long>(performer.get(cv::CAP_PROP_FRAME_COUNT)),
                                static_cast<long>(avatar.get(cv::CAP_PROP_FRAME_COUNT)));
    cli::Progress bar("follow", std::max(1L, total));
    cv::Mat p, a;
    while (performer.read(p) && avatar.read(a)) {
        rec.add(p, a);
        bar.update(static_cast<long>(rec.frames()));
    }
    bar.finish();
    if (rec.frames() == 0) return fail(pos[0] + ", " + pos[1] + ": no frames read");
    auto rep = rec.write(args.get("report"), {{"tool", "ftd-eval --follow"}, {"performer", pos[0]}, {"avatar", pos[1]}});
    if (!rep) return fail(rep.error().message);
    std::printf("follow report %s/follow.json (%zu frames)\n%s", args.get("report").c_str(), rec.frames(), rec.table().c_str());
    return 0;
}

}  // namespace

static int run(int argc, char **argv) {
    cli::Parser args("ftd-eval", "--clip PATH --report DIR [--holdout block|every:N] [options]",
                     "Evaluates the FTD method on one performer clip: trains on a training split, "
                     "predicts the\nheld-out frames and writes DIR/report.json, DIR/fig5.png "
                     "(MSE and SCC per eigenERI\ncomponent for eps/nu-SVR, linear/RBF, and ridge) "
                     "and DIR/contact.png (held-out frames:\nreal | geometry-only | FTD | oracle). "
                     "'block' holds out five contiguous fifths of the clip\nin turn (neighbouring "
                     "frames are near copies, so judge by it); 'every:N' holds out every\nN-th "
                     "frame.\n\nexit status: 0 report written, 1 evaluation failed, 2 bad command line.");
    args.option("clip", "PATH", "the performer clip");
    args.flag("follow", "instead: ftd-eval --follow PERFORMER AVATAR --report DIR, the follow report of a recorded\n"
              "avatar video against the performer's (dlib afresh on every frame; r and gain per feature)");
    args.option("report", "DIR", "folder for report.json, fig5.png and contact.png");
    args.option("holdout", "PROTOCOL", "block or every:N", "block");
    args.option("sheet-rows", "N", "held-out frames on the contact sheet", "8");
    args.option("compare-components", "K", "the variants are compared on the first K components (the default --svr is always trained on all, for the reenactment)", "30");
    tools::declareLearningOptions(args);
    int code = 0;
    if (!args.parse(argc, argv, code)) return code;
    if (args.isSet("follow")) return runFollow(args);
    if (!args.has("clip") || !args.has("report")) return fail("--clip and --report are required (see --help)", 2);
    const std::string protocol = args.get("holdout");
    if (protocol != "block" && !(protocol.rfind("every:", 0) == 0 && protocol.size() > 6 &&
                                 protocol.find_first_not_of("0123456789", 6) == std::string::npos &&
                                 std::stoi(protocol.substr(6)) >= 2 && std::stoi(protocol.substr(6)) <= 100)) {
        return fail("--holdout: expected 'block' or 'every:N' with N in 2..100, got '" + protocol + "'", 2);
    }
    tools::ClipOptions clipOpts;
    texture::TrainerOptions opts;
    int sheetRows = 8, compareK = 30;
    try {
        clipOpts = tools::clipOptions(args);
        opts = tools::trainerOptions(args);
        sheetRows = static_cast<int>(args.getInt("sheet-rows", 1, 40));
        compareK = static_cast<int>(args.getInt("compare-components", 1, 10000));
    } catch (const std::exception &e) {
        return fail(e.what(), 2);
    }
    const std::string dir = args.get("report");
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir)) return fail(dir + ": cannot create the report folder (" + ec.message() + ")");
    const auto start = std::chrono::steady_clock::now();

    std::optional<face::FaceLandmarker> lm;
    if (clipOpts.annotations.empty()) {
        auto l = tools::openLandmarker(args.get("landmarks"));
        if (!l) return fail(l.error().message);
        lm.emplace(std::move(*l));
    }
    auto clip = tools::loadPerformerClip(args.get("clip"), clipOpts, lm ? &*lm : nullptr);
    if (!clip) return fail(clip.error().message);
    for (const auto &w : clip->warnings) std::cerr << "ftd-eval: warning: " << w << "\n";
    auto set = texture::alignFrames(clip->neutral, clip->frames, opts);
    if (!set) return fail(set.error().message);
    const int n = static_cast<int>(set->crops.size());
    int neutralRow = 0;
    for (int i = 0; i < n; ++i) {
        if (set->frameIndex[static_cast<std::size_t>(i)] == clip->neutral.index) neutralRow = i;
    }

    // The component count: the variance target on the whole clip, then fixed for every fold so
    // that per-component scores line up.
    texture::FtdModel geo = set->geometry;
    geo.finalise();
    const texture::EriLayout &layout = geo.eriLayout();
    const Eigen::MatrixXf all = texture::eriMatrix(*set, layout, {});
    auto pcaAll = texture::fitPca(all, opts.pca);
    if (!pcaAll) return fail(pcaAll.error().message);
    const int k = pcaAll->components();
    std::cerr << "ftd-eval: " << n << " frames, " << k << " components keep "
              << 100 * pcaAll->keptShare() << "% of the ratio-image variance\n";
    texture::TrainerOptions foldOpts = opts;
    foldOpts.pca.fixedComponents = k;

    const cv::Mat maskBin = geo.mask > 0.5;
    cv::Mat maskF = geo.mask;
    cv::Mat brow = texture::browRegion(geo.neutralControl, opts.layout.size) & maskBin;
    cv::Mat cheek = texture::cheekRegion(geo.neutralControl, opts.layout.size) & maskBin;
    cv::Mat browF, cheekF;
    brow.convertTo(browF, CV_32F, 1 / 255.0);
    cheek.convertTo(cheekF, CV_32F, 1 / 255.0);

    const auto splits = makeSplits(protocol, n, neutralRow);
    // Localised (--regions local): the reenactment is the localised model's, trained per fold by
    // trainModel() as ftd-train would; the per-component scores stay those of the global
    // eigenERIs, for the default regressor only.
    const bool localised = opts.regions == texture::RegionLayout::Local;
    const std::vector<RegressorKind> kinds = localised ? std::vector<RegressorKind>{opts.regressor.kind} : kVariants;
    int localComponents = 0;
    std::vector<texture::FtdModel> localModels;  // per fold
    std::map<int, std::pair<std::size_t, std::vector<float>>> localPrediction;  // row: fold, coefficients
    std::map<RegressorKind, std::vector<std::vector<double>>> mse, scc;  // per fold, per component
    Quality qGeo, qFtd, qOracle;
    std::vector<int> testRows;
    std::map<int, cv::Mat> ftdImage, oracleImage;
    cli::Progress bar("folds x variants", static_cast<long>(splits.size() * kinds.size()));
    long step = 0;
    for (const Split &s : splits) {
        const Eigen::MatrixXf xt = texture::eriMatrix(*set, layout, s.train);
        auto pca = texture::fitPca(xt, foldOpts.pca);
        if (!pca) return fail(pca.error().message);
        const int kk = pca->components();
        const Eigen::MatrixXf xtc = xt.rowwise() - pca->mean.transpose();
        const Eigen::MatrixXd yt = (xtc * pca->basis).cast<double>();
        const Eigen::MatrixXf xs = texture::eriMatrix(*set, layout, s.test);
        const Eigen::MatrixXd ys = ((xs.rowwise() - pca->mean.transpose()) * pca->basis).cast<double>();
        Eigen::MatrixXd ft(static_cast<Eigen::Index>(s.train.size()), set->faps.cols()),
            fs(static_cast<Eigen::Index>(s.test.size()), set->faps.cols());
        for (std::size_t i = 0; i < s.train.size(); ++i) ft.row(static_cast<Eigen::Index>(i)) = set->faps.row(s.train[i]);
        for (std::size_t i = 0; i < s.test.size(); ++i) fs.row(static_cast<Eigen::Index>(i)) = set->faps.row(s.test[i]);
        // Scores in units of each component's training spread.
        Eigen::VectorXd sd(kk);
        for (int j = 0; j < kk; ++j) sd[j] = std::sqrt(std::max(1e-20, pca->eigenvalues[j]));
        const int kc = std::min(kk, compareK);
        std::optional<texture::FtdModel> local;
        if (localised) {
            auto m = texture::trainModel(*set, s.train, opts);
            if (!m) return fail(m.error().message);
            local = std::move(*m);
            localComponents = std::max(localComponents, local->pca.components());
            localModels.push_back(*local);
        }
        for (RegressorKind kind : kinds) {
            texture::RegressorOptions ro = opts.regressor;
            ro.kind = kind;
            // Only the default variant needs every component (for the images); the others are
            // scored on the leading ones, which is where the variants differ and the time goes.
            const int kt = kind == opts.regressor.kind && !localised ? kk : kc;
            auto reg = texture::FapRegressor::train(ft, yt.leftCols(kt), ro);
            if (!reg) return fail(std::string(texture::toString(kind)) + ": " + reg.error().message);
            const Eigen::MatrixXd pred = reg->predict(fs);
            const auto sc = texture::scoreColumns(ys.leftCols(kc).array().rowwise() / sd.head(kc).transpose().array(),
                                                  pred.leftCols(kc).array().rowwise() / sd.head(kc).transpose().array());
            mse[kind].push_back(sc.mse);
            scc[kind].push_back(sc.scc);
            if (kind == opts.regressor.kind) {
                std::vector<float> v(static_cast<std::size_t>(layout.dims()));
                for (std::size_t i = 0; i < s.test.size(); ++i) {
                    const int row = s.test[i];
                    const cv::Mat &truth = set->crops[static_cast<std::size_t>(row)];
                    const cv::Mat &f0 = set->neutralCrops[static_cast<std::size_t>(set->clipOf[static_cast<std::size_t>(row)])];
                    cv::Mat ftd, oracle;
                    if (local) {
                        std::vector<float> c(static_cast<std::size_t>(local->pca.components()));
                        mpeg4::FapVector f{};
                        for (std::size_t j = 0; j < f.size(); ++j) f[j] = set->faps(row, static_cast<Eigen::Index>(j));
                        local->predictCoefficients(f, c.data());
                        localPrediction[row] = {localModels.size() - 1, c};
                        ftd = texture::applyRatio(f0, local->ratioFromCoefficients(c.data()));
                        const Eigen::VectorXf x = xs.row(static_cast<Eigen::Index>(i)).transpose();
                        local->projectCoefficients(x.data(), c.data());
                        oracle = texture::applyRatio(f0, local->ratioFromCoefficients(c.data()));
                    } else {
                        std::vector<float> c(static_cast<std::size_t>(kk));
                        for (int j = 0; j < kk; ++j) c[static_cast<std::size_t>(j)] = static_cast<float>(pred(static_cast<Eigen::Index>(i), j));
                        pca->reconstruct(c.data(), v.data());
                        ftd = texture::applyRatio(f0, layout.toCropImage(v.data(), maskF));
                        for (int j = 0; j < kk; ++j) c[static_cast<std::size_t>(j)] = static_cast<float>(ys(static_cast<Eigen::Index>(i), j));
                        pca->reconstruct(c.data(), v.data());
                        oracle = texture::applyRatio(f0, layout.toCropImage(v.data(), maskF));
                    }
                    qGeo.add(truth, f0, maskF, browF, cheekF);
                    qFtd.add(truth, ftd, maskF, browF, cheekF);
                    qOracle.add(truth, oracle, maskF, browF, cheekF);
                    testRows.push_back(row);
                    ftdImage[row] = ftd;
                    oracleImage[row] = oracle;
                }
            }
            bar.update(++step);
        }
    }
    bar.finish();

    // Averages over folds, per component.
    json variants;
    std::vector<tools::Series> mseSeries, sccSeries;
    const auto colours = tools::palette();
    std::size_t ci = 0;
    std::printf("%-11s %8s %8s %10s\n", "variant", "MSE", "SCC", "SCC 1-5");
    for (RegressorKind kind : kinds) {
        const int kc = std::min(k, compareK);
        std::vector<double> m(static_cast<std::size_t>(kc), 0), c(static_cast<std::size_t>(kc), 0);
        for (std::size_t f = 0; f < mse[kind].size(); ++f) {
            for (int j = 0; j < kc; ++j) {
                m[static_cast<std::size_t>(j)] += mse[kind][f][static_cast<std::size_t>(j)] / double(mse[kind].size());
                c[static_cast<std::size_t>(j)] += scc[kind][f][static_cast<std::size_t>(j)] / double(scc[kind].size());
            }
        }
        double am = 0, ac = 0, ac5 = 0;
        for (int j = 0; j < kc; ++j) am += m[static_cast<std::size_t>(j)] / kc, ac += c[static_cast<std::size_t>(j)] / kc;
        const int k5 = std::min(5, kc);
        for (int j = 0; j < k5; ++j) ac5 += c[static_cast<std::size_t>(j)] / k5;
        variants[texture::toString(kind)] = {{"mse", am}, {"scc", ac}, {"scc_first5", ac5},
                                             {"mse_per_component", m}, {"scc_per_component", c}};
        std::printf("%-11s %8.3f %8.3f %10.3f\n", texture::toString(kind), am, ac, ac5);
        mseSeries.push_back({std::string(texture::toString(kind)) + " (" + std::to_string(am).substr(0, 5) + ")", m, colours[ci]});
        sccSeries.push_back({std::string(texture::toString(kind)) + " (" + std::to_string(ac).substr(0, 5) + ")", c, colours[ci]});
        ++ci;
    }
    std::string name = clip->path.substr(clip->path.find_last_of('/') + 1);
    if (name.size() > 24) name = name.substr(0, 21) + "...";
    const std::string title = " - " + name + ", " + protocol + " hold-out";
    std::vector<double> share(pcaAll->cumulativeShare.begin(),
                              pcaAll->cumulativeShare.begin() + std::min<std::size_t>(pcaAll->cumulativeShare.size(), static_cast<std::size_t>(std::max(50, 3 * pcaAll->componentsFor(0.97)))));
    const cv::Mat fig = tools::stackVertical(
        {tools::lineChart("MSE per eigenERI component" + title, "component", "MSE / variance", mseSeries, {900, 360}),
         tools::lineChart("Squared correlation (SCC) per component" + title, "component", "SCC", sccSeries, {900, 360}),
         tools::lineChart("Cumulative share of ratio-image variance (" + std::to_string(pcaAll->componentsFor(0.97)) +
                              " components for 97%)", "components", "share", {{"eigenERIs", share, colours[3]}}, {900, 300})});
    cv::imwrite(dir + "/fig5.png", fig);

    // Contact sheet: the most expressive held-out frames, spread over the clip.
    std::vector<std::pair<double, int>> expressive;
    for (int row : testRows) {
        expressive.push_back({cv::norm(set->crops[static_cast<std::size_t>(row)], geo.neutralCrop, cv::NORM_L2, maskBin), row});
    }
    std::sort(expressive.rbegin(), expressive.rend());
    std::vector<int> chosen;
    const int gap = std::max(3, n / (3 * sheetRows));
    for (const auto &[score, row] : expressive) {
        if (static_cast<int>(chosen.size()) >= sheetRows) break;
        if (std::all_of(chosen.begin(), chosen.end(), [&](int c) { return std::abs(c - row) >= gap; })) chosen.push_back(row);
    }
    std::sort(chosen.begin(), chosen.end());
    std::vector<std::vector<cv::Mat>> sheet;
    std::vector<std::string> labels;
    for (int row : chosen) {
        const auto r = static_cast<std::size_t>(row);
        const geometry::PiecewiseAffineWarp toShape(set->cropShapes[r], geo.triangles, opts.layout.size);
        auto show = [&](const cv::Mat &img) { return toShape.apply(img, geo.neutralControl, cv::Scalar::all(255)); };
        const cv::Mat &f0 = set->neutralCrops[static_cast<std::size_t>(set->clipOf[r])];
        sheet.push_back({show(set->crops[r]), show(f0), show(ftdImage[row]), show(oracleImage[row])});
        labels.push_back("frame " + std::to_string(set->frameIndex[r]));
    }
    cv::imwrite(dir + "/contact.png", tools::contactSheet(sheet, {"real", "geometry-only", "FTD", "oracle"}, labels,
                                                          cv::Size(opts.layout.size.width, opts.layout.size.height)));
    if (localised && !localModels.empty()) {
        std::vector<cv::Mat> frames;
        std::vector<const texture::FtdModel *> models;
        std::vector<std::vector<float>> coefficients;
        std::vector<Eigen::VectorXf> truth;
        for (int row : chosen) {
            const auto &[fold, c] = localPrediction.at(row);
            frames.push_back(set->crops[static_cast<std::size_t>(row)]);
            models.push_back(&localModels[fold]);
            coefficients.push_back(c);
            truth.push_back(texture::eriMatrix(*set, layout, {row}).row(0).transpose());
        }
        cv::imwrite(dir + "/regions.png", regionSheet(localModels.front(), frames, models, coefficients, truth, labels));
    }

    json report;
    report["clip"] = clip->path;
    report["protocol"] = protocol;
    report["frames"] = n;
    report["neutral_frame"] = clip->neutral.index;
    report["components"] = k;
    report["compared_components"] = std::min(k, compareK);
    report["variance"] = pcaAll->keptShare();
    report["components_for_variance"] = json::object();
    for (double v : {0.8, 0.9, 0.95, 0.97, 0.99}) {
        report["components_for_variance"][std::to_string(v).substr(0, 4)] = pcaAll->componentsFor(v);
    }
    report["ratio"] = opts.eri.colour ? "colour" : "luma";
    report["eri_scale"] = opts.eri.scale;
    report["variants"] = variants;
    for (const auto &[name, v] : variants.items()) report[name] = v;  // top-level too, by name
    report["regions"] = texture::toString(opts.regions);
    if (localised) report["local_components"] = localComponents;  // the most of any fold
    report["reenactment"] = {{"regressor", texture::toString(opts.regressor.kind)},
                             {"regions", texture::toString(opts.regions)},
                             {"test_frames", qFtd.n},
                             {"geometry_only", qGeo.toJson()},
                             {"ftd", qFtd.toJson()},
                             {"oracle", qOracle.toJson()}};
    report["frames_with_folded_triangles"] = set->framesWithFlips;
    report["warnings"] = clip->warnings;
    report["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (auto w = drivers::writeFileAtomic(dir + "/report.json", report.dump(2) + "\n"); !w) return fail(w.error().describe());
    const auto &re = report["reenactment"];
    std::printf("\n%d frames, %d components (%.1f%% variance), %s hold-out, %d test frames\n", n, k,
                100 * pcaAll->keptShare(), protocol.c_str(), qFtd.n);
    if (localised) std::printf("localised model: %d eigenERIs over its regions (the most of any fold)\n", localComponents);
    std::printf("face PSNR  geometry %.2f  FTD %.2f  oracle %.2f dB\n", re["geometry_only"]["psnr"].get<double>(),
                re["ftd"]["psnr"].get<double>(), re["oracle"]["psnr"].get<double>());
    std::printf("face SSIM  geometry %.4f FTD %.4f oracle %.4f\n", re["geometry_only"]["ssim"].get<double>(),
                re["ftd"]["ssim"].get<double>(), re["oracle"]["ssim"].get<double>());
    std::printf("brow PSNR  geometry %.2f  FTD %.2f  oracle %.2f dB\n", re["geometry_only"]["brow_forehead"]["psnr"].get<double>(),
                re["ftd"]["brow_forehead"]["psnr"].get<double>(), re["oracle"]["brow_forehead"]["psnr"].get<double>());
    std::printf("cheek PSNR geometry %.2f  FTD %.2f  oracle %.2f dB\n", re["geometry_only"]["cheek_nasolabial"]["psnr"].get<double>(),
                re["ftd"]["cheek_nasolabial"]["psnr"].get<double>(), re["oracle"]["cheek_nasolabial"]["psnr"].get<double>());
    std::printf("report in %s (%.0f s)\n", dir.c_str(), report["seconds"].get<double>());
    return 0;
}

int main(int argc, char **argv) {
    // Whatever a library throws on an input nobody tried ends as a message and status 1.
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::cerr << "ftd-eval: unexpected failure: " << e.what() << "\n";
        return 1;
    }
}
