#pragma once
// The status page served at "/": one self-contained HTML document (no external scripts, fonts
// or images, so it works on a kiosk network without internet). It shows /stream.mjpg, the
// camera preview (/preview.mjpg, hidden when it is off), and polls /status.json twice a second
// for the state, fps, latency, counters and one bar per FAP.
#include <string>

namespace ftd::firmware {
const std::string &statusPageHtml();
}
