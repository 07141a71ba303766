#pragma once
// Drawing the live tracker's state on frames (the ftd-track overlay video, and the frames of the
// contact sheets, common/plot/plot.hpp, used to look at what the tracker did). Offline tools
// only.

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/track/face_tracker.hpp"
#include "common/plot/plot.hpp"  // ContactSheet, for the users of the overlay

namespace ftd::tools {

// Draws the box, the 32 FPs and a status line (frame number, state, calibration, visitor,
// quality) on `image` in place. Colours: green tracking, yellow uncertain, red lost, grey
// searching.
void drawTrackOverlay(cv::Mat &image, const track::TrackResult &result, long frameNumber);

}  // namespace ftd::tools
