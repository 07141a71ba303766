#pragma once
// Drawing the live tracker's state on frames (the ftd-track overlay video and the PNG contact
// sheets used to look at what the tracker did). Offline tools only; not thread-safe per object.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/track/face_tracker.hpp"

namespace ftd::tools {

// Draws the box, the 32 FPs and a status line (frame number, state, calibration, visitor,
// quality) on `image` in place. Colours: green tracking, yellow uncertain, red lost, grey
// searching.
void drawTrackOverlay(cv::Mat &image, const track::TrackResult &result, long frameNumber);

// Tiles of frames, `columns` across, each scaled to `tileWidth` pixels wide.
class ContactSheet {
public:
    ContactSheet(int columns, int tileWidth) : columns_(columns), tileWidth_(tileWidth) {}
    void add(const cv::Mat &image);
    bool empty() const { return tiles_.empty(); }
    cv::Mat render() const;  // one image; black where the last row is short

private:
    int columns_;
    int tileWidth_;
    std::vector<cv::Mat> tiles_;
};

}  // namespace ftd::tools
