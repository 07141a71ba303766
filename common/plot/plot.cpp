#include "common/plot/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace ftd::tools {

std::vector<cv::Scalar> palette() {
    return {{180, 119, 31}, {14, 127, 255}, {44, 160, 44}, {40, 39, 214}, {189, 103, 148},
            {75, 86, 140},  {194, 119, 227}, {127, 127, 127}};
}

namespace {
void text(cv::Mat &m, const std::string &s, cv::Point p, double scale = 0.45,
          cv::Scalar c = {30, 30, 30}, int thick = 1) {
    cv::putText(m, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, c, thick, cv::LINE_AA);
}
std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, std::abs(v) >= 100 ? "%.0f" : std::abs(v) >= 1 ? "%.1f" : "%.2f", v);
    return b;
}
}  // namespace

cv::Mat lineChart(const std::string &title, const std::string &xLabel, const std::string &yLabel,
                  const std::vector<Series> &series, cv::Size size, bool yFromZero) {
    cv::Mat m(size, CV_8UC3, cv::Scalar::all(255));
    // The legend has a column of its own right of the plot: drawn inside, it covered the curves
    // (fig5.png's MSE curves run along the top right where the legend was).
    int legend = 0;
    for (const auto &s : series) {
        int base = 0;
        legend = std::max(legend, cv::getTextSize(s.label, cv::FONT_HERSHEY_SIMPLEX, 0.42, 1, &base).width + 36);
    }
    legend = std::min(legend, size.width / 3);
    const int l = 60, r = 20 + legend, t = 46, b = 44;
    const cv::Rect plot(l, t, size.width - l - r, size.height - t - b);
    std::size_t n = 1;
    double lo = yFromZero ? 0 : 1e300, hi = -1e300;
    for (const auto &s : series) {
        n = std::max(n, s.y.size());
        for (double v : s.y) {
            if (!std::isfinite(v)) continue;
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
    }
    if (!(hi > lo)) hi = lo + 1;
    hi += 0.05 * (hi - lo);
    auto px = [&](double i) { return plot.x + (n > 1 ? (i / double(n - 1)) * plot.width : plot.width / 2.0); };
    auto py = [&](double v) { return plot.y + plot.height - (v - lo) / (hi - lo) * plot.height; };
    for (int k = 0; k <= 4; ++k) {
        const double v = lo + (hi - lo) * k / 4;
        const int y = static_cast<int>(py(v));
        cv::line(m, {plot.x, y}, {plot.x + plot.width, y}, {225, 225, 225}, 1);
        text(m, fmt(v), {6, y + 4}, 0.4);
    }
    for (std::size_t k = 0; k < n; k += std::max<std::size_t>(1, n / 10)) {
        const int x = static_cast<int>(px(double(k)));
        text(m, std::to_string(k + 1), {x - 6, plot.y + plot.height + 16}, 0.4);
    }
    cv::rectangle(m, plot, {90, 90, 90}, 1);
    text(m, title, {l, 22}, 0.55, {0, 0, 0}, 1);
    text(m, xLabel, {plot.x + plot.width / 2 - 40, size.height - 8}, 0.45);
    text(m, yLabel, {6, t - 14}, 0.4, {80, 80, 80});  // above the top tick's value
    int ly = plot.y + 16;
    for (const auto &s : series) {
        std::vector<cv::Point> pts;
        for (std::size_t i = 0; i < s.y.size(); ++i) {
            if (std::isfinite(s.y[i])) pts.emplace_back(static_cast<int>(px(double(i))), static_cast<int>(py(s.y[i])));
        }
        if (pts.size() > 1) cv::polylines(m, pts, false, s.colour, 2, cv::LINE_AA);
        for (const auto &p : pts) {
            if (s.y.size() <= 40) cv::circle(m, p, 2, s.colour, cv::FILLED, cv::LINE_AA);
        }
        const int lx = plot.x + plot.width + 10;
        cv::line(m, {lx, ly - 4}, {lx + 20, ly - 4}, s.colour, 2);
        text(m, s.label, {lx + 26, ly}, 0.42);
        ly += 16;
    }
    return m;
}

cv::Mat contactSheet(const std::vector<std::vector<cv::Mat>> &rows,
                     const std::vector<std::string> &titles, const std::vector<std::string> &labels,
                     cv::Size cell) {
    const int head = titles.empty() ? 0 : 24, side = labels.empty() ? 0 : 96;
    std::size_t cols = titles.size();
    for (const auto &r : rows) cols = std::max(cols, r.size());
    cv::Mat m(head + static_cast<int>(rows.size()) * cell.height, side + static_cast<int>(cols) * cell.width, CV_8UC3,
              cv::Scalar::all(255));
    for (std::size_t c = 0; c < titles.size(); ++c) {
        text(m, titles[c], {side + static_cast<int>(c) * cell.width + 4, 17}, 0.45);
    }
    for (std::size_t r = 0; r < rows.size(); ++r) {
        const int y = head + static_cast<int>(r) * cell.height;
        if (r < labels.size()) text(m, labels[r], {4, y + cell.height / 2}, 0.4);
        for (std::size_t c = 0; c < rows[r].size(); ++c) {
            cv::Mat img = rows[r][c];
            if (img.empty()) continue;
            if (img.channels() == 1) cv::cvtColor(img, img, cv::COLOR_GRAY2BGR);
            if (img.depth() != CV_8U) img.convertTo(img, CV_8U, 255);
            cv::Mat fitted;
            cv::resize(img, fitted, cell, 0, 0, cv::INTER_AREA);
            fitted.copyTo(m(cv::Rect(side + static_cast<int>(c) * cell.width, y, cell.width, cell.height)));
        }
    }
    return m;
}

void ContactSheet::add(const cv::Mat &image) {
    cv::Mat tile;
    const double s = static_cast<double>(tileWidth_) / image.cols;
    cv::resize(image, tile, cv::Size(tileWidth_, std::max(1, static_cast<int>(image.rows * s))), 0,
               0, cv::INTER_AREA);
    tiles_.push_back(tile);
}

cv::Mat ContactSheet::render() const {
    if (tiles_.empty()) return {};
    int tileHeight = 0;
    for (const auto &t : tiles_) tileHeight = std::max(tileHeight, t.rows);
    const std::size_t cols = static_cast<std::size_t>(std::max(1, columns_));
    std::vector<std::vector<cv::Mat>> rows;
    for (std::size_t i = 0; i < tiles_.size(); ++i) {
        if (i % cols == 0) rows.emplace_back();
        rows.back().push_back(tiles_[i]);
    }
    return contactSheet(rows, {}, {}, {tileWidth_, tileHeight});
}

cv::Mat stackVertical(const std::vector<cv::Mat> &images) {
    int w = 0, h = 0;
    for (const auto &i : images) {
        w = std::max(w, i.cols);
        h += i.rows;
    }
    cv::Mat m(h, w, CV_8UC3, cv::Scalar::all(255));
    int y = 0;
    for (const auto &i : images) {
        i.copyTo(m(cv::Rect(0, y, i.cols, i.rows)));
        y += i.rows;
    }
    return m;
}

}  // namespace ftd::tools
