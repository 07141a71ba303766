#include "tools/common/follow_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "drivers/files/file_io.hpp"
#include "common/plot/plot.hpp"

namespace ftd::tools {

using nlohmann::json;

namespace {

constexpr int kThumbWidth = 200;

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

// The face and some of its surroundings (the jaw has room to drop), scaled to the thumbnail width;
// the whole frame when no face was found.
cv::Mat thumbnail(const cv::Mat &frame, const std::optional<cv::Rect> &box) {
    cv::Rect r(cv::Point(0, 0), frame.size());
    if (box && !box->empty()) {
        const int dx = box->width / 3, top = box->height / 2, bottom = box->height / 3;
        r = cv::Rect(box->x - dx, box->y - top, box->width + 2 * dx, box->height + top + bottom) & r;
    }
    cv::Mat out;
    const double k = static_cast<double>(kThumbWidth) / std::max(1, r.width);
    cv::resize(frame(r), out, cv::Size(kThumbWidth, std::max(1, static_cast<int>(std::lround(r.height * k)))), 0, 0,
               cv::INTER_AREA);
    return out;
}

std::string fixed(double v, int digits) {
    char b[32];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
}

}  // namespace

FaceMeter::FaceMeter(face::FaceLandmarker &landmarker, std::vector<double> scales)
    : landmarker_(&landmarker), scales_(std::move(scales)) {
    if (scales_.empty()) scales_ = {1.0};
}

std::optional<face::FeatureVector> FaceMeter::measure(const cv::Mat &frame, cv::Rect *box, const cv::Rect &within) {
    const cv::Rect roi = within.empty() ? cv::Rect(cv::Point(0, 0), frame.size()) : within & cv::Rect(cv::Point(0, 0), frame.size());
    if (roi.empty()) return std::nullopt;
    const cv::Mat search = frame(roi);
    for (std::size_t k = 0; k < scales_.size(); ++k) {
        const auto faces = landmarker_->detect(search, {scales_[k]});
        if (faces.empty()) continue;
        if (k > 0) std::rotate(scales_.begin(), scales_.begin() + static_cast<long>(k), scales_.begin() + static_cast<long>(k) + 1);
        cv::Rect2d found = faces.front().rect;
        found.x += roi.x;
        found.y += roi.y;
        const mpeg4::IbugLandmarks lm = landmarker_->fit(frame, found);
        if (box) {
            std::vector<cv::Point2f> pts;
            for (const Point &p : lm) pts.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
            *box = cv::boundingRect(pts);
        }
        return face::measureFeatures(lm);
    }
    return std::nullopt;
}

void FollowRecorder::add(const cv::Mat &performerFrame, const cv::Mat &avatarFrame, const cv::Rect &avatarWithin,
                         std::optional<face::FeatureVector> asked) {
    asked_.push_back(asked);
    cv::Rect bp, ba;
    const bool lost = performerFrame.empty();
    p_.push_back(lost ? std::nullopt : performer_->measure(performerFrame, &bp));
    a_.push_back(avatar_->measure(avatarFrame, &ba, avatarWithin));
    thumbsA_.push_back(thumbnail(avatarFrame, a_.back() ? std::optional<cv::Rect>(ba) : std::nullopt));
    thumbsP_.push_back(lost ? cv::Mat(thumbsA_.back().size(), CV_8UC3, cv::Scalar::all(0))
                            : thumbnail(performerFrame, p_.back() ? std::optional<cv::Rect>(bp) : std::nullopt));
}

std::optional<FollowRecorder::Split> FollowRecorder::split() const {
    if (std::none_of(asked_.begin(), asked_.end(), [](const auto &v) { return v.has_value(); })) return std::nullopt;
    return Split{face::followStats(p_, asked_), face::followStats(asked_, a_)};
}

std::string FollowRecorder::table() const {
    const auto st = stats();
    const auto split = this->split();
    std::ostringstream os;
    os << "feature         r      gain   sd perf.  sd avatar  moved" << (split ? "   gain asked  gain read" : "") << "\n";
    for (std::size_t k = 0; k < face::kFeatureCount; ++k) {
        char line[160];
        std::snprintf(line, sizeof line, "%-14s %6.3f %6.3f  %8.4f  %9.4f  %-5s", face::featureName(k), st[k].r,
                      st[k].gain, st[k].sdPerformer, st[k].sdAvatar, st[k].moved ? "yes" : "no");
        os << line;
        if (split) {
            std::snprintf(line, sizeof line, "  %10.3f  %9.3f", split->asked[k].gain, split->read[k].gain);
            os << line;
        }
        os << "\n";
    }
    return os.str();
}

Result<json> FollowRecorder::write(const std::string &dir, const json &about) const {
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) return makeError(ErrorCode::IoError, dir + ": cannot create the report folder: " + ec.message());
    const auto st = stats();
    const std::size_t n = p_.size();
    int withP = 0, withA = 0, both = 0;
    for (std::size_t i = 0; i < n; ++i) withP += p_[i].has_value(), withA += a_[i].has_value(), both += p_[i] && a_[i];

    json features = json::object();
    double minR = 1, minGain = 1e300, maxGain = 0;
    std::string worst;
    const auto split = this->split();
    for (std::size_t k = 0; k < face::kFeatureCount; ++k) {
        features[face::featureName(k)] = {{"r", st[k].r}, {"gain", st[k].gain}, {"sd_performer", st[k].sdPerformer},
                                          {"sd_avatar", st[k].sdAvatar}, {"frames", st[k].frames}, {"moved", st[k].moved}};
        if (split) {
            // The gain in two: performer -> asked (the FAPs and their units) and asked -> read.
            features[face::featureName(k)]["asked"] = {{"gain", split->asked[k].gain}, {"r", split->asked[k].r}};
            features[face::featureName(k)]["read"] = {{"gain", split->read[k].gain}, {"r", split->read[k].r}};
        }
        if (!st[k].moved) continue;
        if (st[k].r < minR) minR = st[k].r, worst = face::featureName(k);
        minGain = std::min(minGain, st[k].gain);
        maxGain = std::max(maxGain, st[k].gain);
    }
    // Per frame, every feature of both (null where no face was found): for plots of one's own.
    json series = json::object();
    for (std::size_t k = 0; k < face::kFeatureCount; ++k) {
        json sp = json::array(), sa = json::array();
        for (std::size_t i = 0; i < n; ++i) {
            sp.push_back(p_[i] ? json(std::round((*p_[i])[k] * 1e5) / 1e5) : json(nullptr));
            sa.push_back(a_[i] ? json(std::round((*a_[i])[k] * 1e5) / 1e5) : json(nullptr));
        }
        series[face::featureName(k)] = {{"performer", sp}, {"avatar", sa}};
        if (split) {
            json sk = json::array();
            for (std::size_t i = 0; i < n; ++i) {
                sk.push_back(asked_[i] ? json(std::round((*asked_[i])[k] * 1e5) / 1e5) : json(nullptr));
            }
            series[face::featureName(k)]["asked"] = sk;
        }
    }
    json report = {{"about", about},
                   {"meter", "dlib HOG detection and 68-point fit afresh on every frame of both; lengths in inter-ocular "
                             "distances in the face's own frame; r = Pearson, gain = least-squares slope avatar on performer"},
                   {"frames", n}, {"rest_frame", rest_ ? json(*rest_) : json(nullptr)}, {"performer_faces", withP}, {"avatar_faces", withA}, {"pairs", both},
                   {"features", features},
                   {"summary", {{"min_r_moved", worst.empty() ? json(nullptr) : json(minR)}, {"worst", worst},
                                {"min_gain_moved", worst.empty() ? json(nullptr) : json(minGain)},
                                {"max_gain_moved", worst.empty() ? json(nullptr) : json(maxGain)}}},
                   {"series", series}};
    if (auto w = drivers::writeFileAtomic(dir + "/follow.json", report.dump(2) + "\n"); !w) return w.error();

    // Each feature over time, performer and avatar each centred on its own median (the faces
    // differ in build; what must agree is the movement).
    std::vector<cv::Mat> charts;
    for (std::size_t k = 0; k < face::kFeatureCount; ++k) {
        std::vector<double> vp, va;
        for (std::size_t i = 0; i < n; ++i) {
            if (p_[i]) vp.push_back((*p_[i])[k]);
            if (a_[i]) va.push_back((*a_[i])[k]);
        }
        const double mp = median(vp), ma = median(va);
        Series sp{"performer", {}, palette()[0]}, sa{"avatar", {}, palette()[1]};
        for (std::size_t i = 0; i < n; ++i) {
            sp.y.push_back(p_[i] ? (*p_[i])[k] - mp : NAN);
            sa.y.push_back(a_[i] ? (*a_[i])[k] - ma : NAN);
        }
        const std::string title = std::string(face::featureName(k)) + "  r " + fixed(st[k].r, 2) + "  gain " +
                                  fixed(st[k].gain, 2) + (st[k].moved ? "" : "  (still)");
        charts.push_back(lineChart(title, "frame", k == static_cast<std::size_t>(face::Feature::HeadRoll) ? "deg" : "IOD",
                                   {sp, sa}, {520, 220}, false));
    }
    std::vector<cv::Mat> rows;
    for (std::size_t k = 0; k < charts.size(); k += 3) {
        std::vector<cv::Mat> row(charts.begin() + static_cast<long>(k),
                                 charts.begin() + static_cast<long>(std::min(charts.size(), k + 3)));
        cv::Mat line;
        cv::hconcat(row, line);
        rows.push_back(line);
    }
    if (!rows.empty() && !cv::imwrite(dir + "/follow.png", stackVertical(rows))) {
        return makeError(ErrorCode::IoError, dir + "/follow.png: cannot write");
    }

    // The most expressive frames: the performer's features furthest from its rest frame (or its
    // median), in units of each feature's spread, spread in time.
    const bool haveRest = rest_ && *rest_ < n && p_[*rest_];
    std::vector<double> med(face::kFeatureCount, 0), sd(face::kFeatureCount, 1);
    for (std::size_t k = 0; k < face::kFeatureCount; ++k) {
        std::vector<double> v;
        for (const auto &f : p_) if (f) v.push_back((*f)[k]);
        med[k] = haveRest ? (*p_[*rest_])[k] : median(v);
        sd[k] = std::max(1e-6, st[k].sdPerformer);
    }
    std::vector<double> score(n, -1);
    for (std::size_t i = 0; i < n; ++i) {
        if (!p_[i]) continue;
        double s = 0;
        for (std::size_t k = 0; k + 1 < face::kFeatureCount; ++k) s += std::abs((*p_[i])[k] - med[k]) / sd[k];
        score[i] = s;
    }
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return score[a] > score[b]; });
    std::vector<std::size_t> pick;
    if (haveRest) pick.push_back(*rest_);
    const std::size_t gap = std::max<std::size_t>(1, n / 20);
    for (std::size_t i : order) {
        if (pick.size() >= 8 || score[i] < 0) break;
        bool far = true;
        for (std::size_t j : pick) far = far && (i > j ? i - j : j - i) >= gap;
        if (far) pick.push_back(i);
    }
    std::sort(pick.begin(), pick.end());
    if (!pick.empty()) {
        std::vector<std::vector<cv::Mat>> cells;
        std::vector<std::string> labels;
        int h = 0;
        for (std::size_t i : pick) h = std::max({h, thumbsP_[i].rows, thumbsA_[i].rows});
        for (std::size_t i : pick) {
            cells.push_back({thumbsP_[i], thumbsA_[i]});
            labels.push_back((haveRest && i == *rest_ ? "rest #" : "#") + std::to_string(i));
        }
        const cv::Mat sheet = contactSheet(cells, {"performer", "avatar"}, labels, cv::Size(kThumbWidth, h));
        if (!cv::imwrite(dir + "/follow_sheet.png", sheet)) {
            return makeError(ErrorCode::IoError, dir + "/follow_sheet.png: cannot write");
        }
    }
    return report;
}

}  // namespace ftd::tools
