#include "tools/common/track_draw.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/imgproc.hpp>

namespace ftd::tools {

namespace {
cv::Scalar stateColour(track::TrackState s) {
    switch (s) {
        case track::TrackState::Tracking: return {60, 220, 60};
        case track::TrackState::Uncertain: return {0, 220, 255};
        case track::TrackState::Lost: return {40, 40, 255};
        case track::TrackState::Searching: return {160, 160, 160};
    }
    return {255, 255, 255};
}
}  // namespace

void drawTrackOverlay(cv::Mat &image, const track::TrackResult &r, long frameNumber) {
    const cv::Scalar colour = stateColour(r.state);
    const double unit = std::max(1.0, image.cols / 400.0);  // line widths scale with the frame
    const int thick = static_cast<int>(std::lround(unit));
    if (r.hasFace() || r.state == track::TrackState::Lost) {
        cv::rectangle(image, r.box, colour, thick);
        for (const Point &p : r.fps.points()) {
            cv::circle(image, cv::Point2d(p.x, p.y), static_cast<int>(std::lround(1.5 * unit)),
                       colour, cv::FILLED, cv::LINE_AA);
        }
    }
    char line[160];
    std::snprintf(line, sizeof line, "%ld %s", frameNumber, track::toString(r.state));
    char line2[160];
    if (r.quality.checked) {
        std::snprintf(line2, sizeof line2, "v%d %s res %.2f det %.2f", r.visitor,
                      track::toString(r.calibration), r.quality.shapeResidual,
                      r.quality.detectorScore);
    } else {
        std::snprintf(line2, sizeof line2, "v%d %s res %.2f", r.visitor,
                      track::toString(r.calibration), r.quality.shapeResidual);
    }
    const double fs = 0.45 * unit;
    for (int pass = 0; pass < 2; ++pass) {
        const cv::Scalar c = pass == 0 ? cv::Scalar(0, 0, 0) : colour;
        const int t = pass == 0 ? thick + 2 : thick;
        cv::putText(image, line, cv::Point(4, static_cast<int>(16 * unit)), cv::FONT_HERSHEY_SIMPLEX,
                    fs, c, t, cv::LINE_AA);
        cv::putText(image, line2, cv::Point(4, static_cast<int>(32 * unit)),
                    cv::FONT_HERSHEY_SIMPLEX, fs, c, t, cv::LINE_AA);
    }
}

}  // namespace ftd::tools
