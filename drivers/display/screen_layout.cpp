#include "drivers/display/screen_layout.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace ftd::drivers {
namespace {

cv::Mat asBgr(const cv::Mat &m) {
    if (m.channels() == 3) return m;
    cv::Mat out;
    cv::cvtColor(m, out, m.channels() == 4 ? cv::COLOR_BGRA2BGR : cv::COLOR_GRAY2BGR);
    return out;
}

void pasteFitted(const cv::Mat &picture, const cv::Rect &where, cv::Mat &screen) {
    if (where.width <= 0 || where.height <= 0) return;
    cv::Mat roi = screen(where);
    // INTER_AREA shrinks without aliasing; growing a small portrait to a big screen wants linear.
    const int interpolation = where.width < picture.cols ? cv::INTER_AREA : cv::INTER_LINEAR;
    cv::resize(asBgr(picture), roi, where.size(), 0, 0, interpolation);
}

}  // namespace

cv::Rect letterbox(cv::Size picture, cv::Size screen) {
    const double scale = std::min(static_cast<double>(screen.width) / picture.width,
                                  static_cast<double>(screen.height) / picture.height);
    const int w = std::clamp(static_cast<int>(std::lround(picture.width * scale)), 1, screen.width);
    const int h = std::clamp(static_cast<int>(std::lround(picture.height * scale)), 1, screen.height);
    return {(screen.width - w) / 2, (screen.height - h) / 2, w, h};
}

cv::Mat composeScreen(const cv::Mat &avatar, const cv::Mat &camera, const std::string &banner,
                      cv::Size screen, const ScreenLayoutOptions &options) {
    cv::Mat out(screen, CV_8UC3, cv::Scalar::all(0));
    if (avatar.empty() || screen.width <= 0 || screen.height <= 0) return out;
    pasteFitted(avatar, letterbox(avatar.size(), screen), out);
    if (options.inset && !camera.empty()) {
        const double f = std::clamp(options.insetFraction, 0.05, 0.5);
        const cv::Size box(std::max(1, static_cast<int>(screen.width * f)),
                           std::max(1, static_cast<int>(screen.height * f)));
        const cv::Rect fit = letterbox(camera.size(), box);
        const int margin = std::max(2, screen.width / 100);
        const cv::Rect where(screen.width - fit.width - margin, screen.height - fit.height - margin,
                             fit.width, fit.height);
        if (where.x >= 0 && where.y >= 0) {
            pasteFitted(camera, where, out);
            cv::rectangle(out, where, cv::Scalar(200, 200, 200), 1);
        }
    }
    if (options.banner && !banner.empty()) {
        // Sized to the screen: legible from a step away on 800x480 and on 1920x1080 alike.
        const double scale = std::max(0.5, screen.height / 720.0);
        const int thickness = std::max(1, static_cast<int>(std::lround(2 * scale)));
        int base = 0;
        const cv::Size text = cv::getTextSize(banner, cv::FONT_HERSHEY_SIMPLEX, scale, thickness, &base);
        const int pad = text.height / 2 + 2;
        const int barHeight = std::min(screen.height, text.height + base + 2 * pad);
        cv::Mat bar = out(cv::Rect(0, screen.height - barHeight, screen.width, barHeight));
        bar *= 0.35;  // darkened, not blacked out: the chin stays visible through it
        const cv::Point origin(std::max(pad, (screen.width - text.width) / 2),
                               screen.height - pad - base);
        cv::putText(out, banner, origin, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(255, 255, 255),
                    thickness, cv::LINE_AA);
    }
    return out;
}

}  // namespace ftd::drivers
