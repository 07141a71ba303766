#pragma once
// The device's two web pages, served by the HTTP server (http_server.hpp); static HTML with a
// script, nothing generated per request.
//  - statusPageHtml(): the operator's page at "/": the avatar, the camera with its 32 FPs, the
//    state, fps, latency, counters, what the device runs (version, uptime, source, model,
//    target), the FAP bars, and the operator's controls when they are on. It fits an 800x480
//    kiosk screen (state and fps above the pictures) and a phone (one column).
//  - screenPageHtml(): "/screen", the avatar alone, letter-boxed on black, for a browser in
//    kiosk mode on the kiosk's own screen.
// Both read the MJPEG streams with fetch() rather than <img src>, so that a stream that ends
// (the daemon restarted, a network blip) or stalls is opened again, with a backoff, instead of
// freezing on its last picture; window.ftdFrames counts the pictures each stream received and
// window.ftdReconnects the reconnections (the browser test reads both).
// Thread-safety: the strings are built once (function-local statics) and then only read.

#include <string>

namespace ftd::firmware {

const std::string &statusPageHtml();
const std::string &screenPageHtml();

}  // namespace ftd::firmware
