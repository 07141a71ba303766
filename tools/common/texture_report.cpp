#include "tools/common/texture_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "common/plot/plot.hpp"

namespace ftd::tools {
namespace {

cv::Point2f at(const mpeg4::FeaturePoints &f, int group, int index) {
    const Point p = f.at({group, index});
    return {static_cast<float>(p.x), static_cast<float>(p.y)};
}

cv::Point ip(cv::Point2f p) { return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))}; }

void ellipse(cv::Mat &m, cv::Point2f c, double ax, double ay) {
    cv::ellipse(m, ip(c), cv::Size(std::max(1, static_cast<int>(ax)), std::max(1, static_cast<int>(ay))), 0, 0, 360,
                cv::Scalar(255), cv::FILLED);
}

// Mean of the lowest or highest fifth of `v` ordered by `key`.
double fifthMean(const std::vector<double> &v, const std::vector<double> &key, bool top) {
    std::vector<std::size_t> order(v.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
    const std::size_t n = std::max<std::size_t>(1, v.size() / 5);
    double s = 0;
    for (std::size_t i = 0; i < n && i < order.size(); ++i) s += v[order[top ? order.size() - 1 - i : i]];
    return order.empty() ? 0.0 : s / static_cast<double>(std::min(n, order.size()));
}

double percentile(std::vector<float> v, double q) {
    if (v.empty()) return 1.0;
    const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    return v[k];
}

}  // namespace

std::vector<std::pair<std::string, cv::Mat>> faceRegions(const mpeg4::FeaturePoints &f, double d, cv::Size size) {
    auto blank = [&] { return cv::Mat(size, CV_8UC1, cv::Scalar(0)); };
    const cv::Point2f browIL = at(f, 4, 1), browIR = at(f, 4, 2), browOL = at(f, 4, 5), browOR = at(f, 4, 6);
    const cv::Point2f eyeL = at(f, 3, 5), eyeR = at(f, 3, 6), innerL = at(f, 3, 11), innerR = at(f, 3, 12);
    const cv::Point2f cornerL = at(f, 8, 3), cornerR = at(f, 8, 4), lipTop = at(f, 8, 1), lipBottom = at(f, 8, 2);
    const cv::Point2f noseL = at(f, 9, 1), noseR = at(f, 9, 2), chin = at(f, 2, 1);
    const float browTop = std::min({browIL.y, browIR.y, at(f, 4, 3).y, at(f, 4, 4).y});
    const float fd = static_cast<float>(d);

    cv::Mat forehead = blank();
    {
        const float x0 = std::min(browOL.x, browOR.x), x1 = std::max(browOL.x, browOR.x);
        std::vector<cv::Point> poly = {ip({x0, browTop - 0.12f * fd}), ip({x1, browTop - 0.12f * fd}),
                                       ip({x1 - 0.1f * fd, browTop - 0.7f * fd}), ip({x0 + 0.1f * fd, browTop - 0.7f * fd})};
        cv::fillConvexPoly(forehead, poly, cv::Scalar(255));
    }
    cv::Mat glabella = blank();
    {
        const cv::Point2f c = 0.5f * (browIL + browIR);
        const float half = std::max(0.12f * fd, 0.5f * std::abs(browIL.x - browIR.x));
        const float bottom = 0.5f * (innerL.y + innerR.y);
        cv::rectangle(glabella, ip({c.x - half, c.y - 0.2f * fd}), ip({c.x + half, bottom}), cv::Scalar(255), cv::FILLED);
    }
    cv::Mat eyes = blank();
    for (const cv::Point2f &e : {eyeL, eyeR}) ellipse(eyes, e, 0.32 * d, 0.2 * d);
    cv::Mat mouth = blank();
    ellipse(mouth, 0.5f * (cornerL + cornerR), 0.5 * std::abs(cornerL.x - cornerR.x) + 0.1 * d,
            0.5 * std::abs(lipBottom.y - lipTop.y) + 0.1 * d);
    cv::Mat nasolabial = blank();
    {
        // From beside the nose wing down to beside the mouth corner, on each side, outward.
        const float out = 0.12f * fd;
        const cv::Point2f mid = 0.5f * (noseL + noseR);
        for (const auto &[nose, corner] : {std::pair{noseL, cornerL}, std::pair{noseR, cornerR}}) {
            const float s = nose.x < mid.x ? -1.0f : 1.0f;
            cv::line(nasolabial, ip({nose.x + s * out, nose.y}), ip({corner.x + s * out, corner.y}), cv::Scalar(255),
                     std::max(2, static_cast<int>(0.16 * d)));
        }
        nasolabial &= ~mouth;
    }
    cv::Mat chinMask = blank();
    {
        const cv::Point2f c = 0.5f * (lipBottom + chin);
        ellipse(chinMask, c + cv::Point2f(0, 0.05f * fd), 0.35 * d, std::max(2.0f, 0.5f * (chin.y - lipBottom.y) - 0.05f * fd));
        chinMask &= ~mouth;
    }
    cv::Mat face = blank();
    {
        std::vector<cv::Point> pts;
        for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) pts.push_back(ip({static_cast<float>(f[i].x), static_cast<float>(f[i].y)}));
        std::vector<cv::Point> hull;
        cv::convexHull(pts, hull);
        cv::fillConvexPoly(face, hull, cv::Scalar(255));
        face |= forehead | glabella | eyes | nasolabial | mouth | chinMask;
    }
    return {{"face", face},         {"forehead", forehead}, {"glabella", glabella}, {"eyes", eyes},
            {"nasolabial", nasolabial}, {"mouth", mouth},  {"chin", chinMask}};
}

TextureRecorder::TextureRecorder(std::vector<std::pair<std::string, cv::Mat>> regions)
    : regions_(std::move(regions)), texture_(regions_.size()), ratioSample_(regions_.size()) {}

void TextureRecorder::add(const cv::Mat &ftd, const cv::Mat &geometry, double expression) {
    cv::Mat a, b, diff;
    cv::cvtColor(ftd, a, cv::COLOR_BGR2GRAY);
    cv::cvtColor(geometry, b, cv::COLOR_BGR2GRAY);
    cv::absdiff(a, b, diff);
    const bool sample = expression_.size() % 3 == 0;
    for (std::size_t r = 0; r < regions_.size(); ++r) {
        const cv::Mat &mask = regions_[r].second;
        texture_[r].push_back(cv::countNonZero(mask) > 0 ? cv::mean(diff, mask)[0] : 0.0);
        if (!sample) continue;
        // The applied ratio, every 4th masked pixel of every 3rd frame.
        int k = 0;
        for (int y = 0; y < mask.rows; y += 2) {
            const uchar *m = mask.ptr<uchar>(y), *pa = a.ptr<uchar>(y), *pb = b.ptr<uchar>(y);
            for (int x = 0; x < mask.cols; x += 2) {
                if (!m[x] || pb[x] <= 16 || (k++ & 1)) continue;
                ratioSample_[r].push_back(static_cast<float>(pa[x]) / static_cast<float>(pb[x]));
            }
        }
    }
    expression_.push_back(expression);
}

nlohmann::json TextureRecorder::summary() const {
    nlohmann::json out = nlohmann::json::object();
    for (std::size_t r = 0; r < regions_.size(); ++r) {
        const double hi = fifthMean(texture_[r], expression_, true), lo = fifthMean(texture_[r], expression_, false);
        nlohmann::json v = {{"texture_expressive", hi},
                             {"texture_calm", lo},
                             {"ratio_p05", percentile(ratioSample_[r], 0.05)},
                             {"ratio_p95", percentile(ratioSample_[r], 0.95)}};
        v["expressive_over_calm"] = lo > 1e-9 ? nlohmann::json(hi / lo) : nlohmann::json(nullptr);
        out[regions_[r].first] = v;
    }
    return out;
}

Result<nlohmann::json> TextureRecorder::write(const std::string &dir, const nlohmann::json &about) const {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    nlohmann::json j = about;
    j["frames"] = frames();
    j["summary"] = summary();
    j["definition"] = "texture = mean |FTD - geometry-only| in grey levels per region; expressive/calm = "
                      "the 20% of frames with the most / least expression; ratio = FTD / geometry";
    nlohmann::json perFrame = nlohmann::json::object();
    perFrame["expression"] = expression_;
    for (std::size_t r = 0; r < regions_.size(); ++r) perFrame[regions_[r].first] = texture_[r];
    j["per_frame"] = perFrame;
    const std::string path = dir + "/texture.json";
    {
        std::ofstream o(path);
        o << j.dump(1) << "\n";
        if (!o) return makeError(ErrorCode::IoError, path + ": cannot write");
    }
    // Texture per region over the clip, and the expression scaled onto the face's range.
    std::vector<Series> series;
    const auto colours = palette();
    double top = 1e-9;
    for (double v : texture_.empty() ? std::vector<double>{} : texture_[0]) top = std::max(top, v);
    const double etop = expression_.empty() ? 1.0 : std::max(1e-9, *std::max_element(expression_.begin(), expression_.end()));
    std::vector<double> e;
    for (double v : expression_) e.push_back(v / etop * top);
    series.push_back({"expression (scaled)", e, cv::Scalar(160, 160, 160)});
    for (std::size_t r = 0; r < regions_.size(); ++r) {
        series.push_back({regions_[r].first, texture_[r], colours[r % colours.size()]});
    }
    const cv::Mat chart = lineChart("texture: mean |FTD - geometry| per region", "frame", "grey levels", series, {900, 420});
    if (!cv::imwrite(dir + "/texture.png", chart)) return makeError(ErrorCode::IoError, dir + "/texture.png: cannot write");
    return j;
}

std::string TextureRecorder::table() const {
    std::string out = "region        expressive   calm   ratio    applied ratio p5..p95\n";
    const nlohmann::json s = summary();
    for (const auto &[name, mask] : regions_) {
        const auto &v = s[name];
        char line[160];
        const double q = v["expressive_over_calm"].is_null() ? 0.0 : v["expressive_over_calm"].get<double>();
        std::snprintf(line, sizeof line, "%-12s %10.2f %6.2f %7.2f    %.3f..%.3f\n", name.c_str(),
                      v["texture_expressive"].get<double>(), v["texture_calm"].get<double>(), q,
                      v["ratio_p05"].get<double>(), v["ratio_p95"].get<double>());
        out += line;
    }
    return out;
}

}  // namespace ftd::tools
