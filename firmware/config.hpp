#pragma once
// Config: the daemon's whole configuration, one validated, immutable value. It is read from one
// JSON file (config/ftd-puppet.json holds the defaults; config/README.md documents every key),
// then command-line overrides "section.key=value" are applied, then everything is checked before
// any thread or device starts: an unknown key, a wrong type, a value out of range or a missing
// file is an Error whose message is one line naming the key path, e.g.
//   config: tracker.redetect_every: expected an integer >= 1, got -3
// Thread-safety: a plain value; share it read-only or copy it.

#include <string>
#include <string_view>
#include <vector>

#include "core/common/result.hpp"
#include "core/mpeg4/head_pose_3d.hpp"

namespace ftd::firmware {

struct SourceSettings {
    std::string uri = "auto";        // a source URI (drivers/camera/source_uri.hpp)
    int frameTimeoutMs = 1000;       // a frame later than this is a stall
    int retryInitialMs = 200;        // first reconnect delay after the source is lost
    int retryMaxMs = 5000;           // the delay doubles up to this
};

struct TrackerSettings {
    std::string landmarks = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";
    int redetectEvery = 5;           // TrackingConfig::verifyEvery
    int lostAfter = 5;               // QualityConfig::lostAfter
    double searchWidth = 320.0;
    std::string pick = "largest";    // largest | central
    bool smoothing = true;
    double fovDegrees = mpeg4::kDefaultHorizontalFovDegrees;  // PoseConfig::horizontalFovDegrees
};

struct AvatarSettings {
    std::string model;               // the .ftd model (required)
    std::string target;              // the portrait image (required)
    std::string method = "ftd";      // ftd | geometry
    double easeSeconds = 0.5;        // face lost: back to neutral over this long
    int maxWidth = 640;              // the portrait is scaled down to at most this width
    int maxModelMb = 512;            // a larger model file is refused from its header
    int maxTargetMegapixels = 40;    // a larger portrait is refused from its header
    double headRollDegrees = 12.0;   // the avatar's head tilts with the visitor's, up to this (0: never)
    double headYawDegrees = 15.0;    // ... turns left and right with the visitor's (0: never)
    double headPitchDegrees = 10.0;  // ... nods with the visitor's (0: never)
    // Measure at enrolment how much of each FAP group's movement dlib reads back off the
    // portrait, and move its mesh by the inverse (synth::measureResponse).
    bool response = true;
    // "face": a visitor's jaw and lips move the portrait by the two faces' sizes
    // (synth::SynthOptions::mouthByEyeSeparation); "mns": in the portrait's own MPEG-4 units.
    std::string mouthUnits = "face";
    // "face": a visitor whose eyes open wider, for their size, than the portrait's moves its lids
    // by the two faces' sizes, never past shut (synth::SynthOptions::lidsByEyeSeparation);
    // "irisd": in each face's own eye opening, MPEG-4's units.
    std::string lidUnits = "face";
    // "face": a visitor's brows move the portrait by the two faces' sizes
    // (synth::SynthOptions::browsByEyeSeparation); "ens": in the portrait's own MPEG-4 units.
    std::string browUnits = "face";
    // The portraits an operator may switch among (POST /control/target): image files directly
    // in this folder. "" = the folder of avatar.target.
    std::string targetsDir;
};

struct HttpSettings {
    bool enabled = true;
    std::string bind = "127.0.0.1";
    int port = 8080;                 // 0: any free port (tests)
    int maxClients = 8;              // connections for the page, /status.json, /metrics, controls
    int maxStreams = 8;              // MJPEG viewers (/stream.mjpg, /preview.mjpg), apart
    int maxRequestBytes = 8192;
    int requestTimeoutMs = 5000;     // the whole request head must arrive within this (408)
    int jpegQuality = 80;
    bool preview = true;             // the camera preview with the 32 FPs on the page
    // The operator's controls (recalibrate, switch the portrait, reload) are off unless this
    // names a file holding the token (its first line, at least 16 characters); see README
    // "Security".
    std::string controlTokenFile;
};

struct OutputSettings {
    std::string video;               // a video file of the avatar ("" = none)
    std::string fap;                 // a .fap recording ("" = none)
    std::string udp;                 // HOST:PORT for the UDP FAP stream ("" = none)
    double videoFps = 25.0;
    // The JPEG quality of an MJPEG video (.avi, .mkv). Equal to http.jpeg_quality (the default),
    // the video and the page's viewers share one JPEG per frame.
    int videoQuality = 80;
    // The avatar full-screen on the kiosk's own screen (drivers/display/sdl_display.hpp).
    bool display = false;
    std::string displayDriver = "auto";  // auto (SDL chooses) | kmsdrm | x11 | wayland | offscreen
    int displayWidth = 0;            // a window of this size; 0 x 0: full screen
    int displayHeight = 0;
    bool displayInset = false;       // the camera in a corner
    bool displayBanner = true;       // "Look at the camera", "Hold still..." for the visitor
};

struct PipelineSettings {
    int queueDepth = 2;              // frames each queue holds before the oldest is dropped
    double stopAfterSeconds = 0.0;   // > 0: stop after this long (tests, demos)
};

struct Config {
    SourceSettings source;
    TrackerSettings tracker;
    AvatarSettings avatar;
    HttpSettings http;
    OutputSettings output;
    PipelineSettings pipeline;
    std::string logLevel = "info";   // debug | info | warn | error
    // The status line every 10 s (state, fps, latency, counts): debug | info. At debug it stays
    // out of the journal by default (8.6k lines a day at info); sd_notify's STATUS= always has it.
    std::string statusLogLevel = "debug";
};

// Parses and validates. `text` is the file's JSON; `overrides` are "path=value" strings whose
// value is JSON when it parses as JSON and a string otherwise; `name` names the file in errors.
// Relative file paths (avatar.model, avatar.target, tracker.landmarks, output.video,
// output.fap) in `text` are taken relative to `baseDir` (the config file's folder; "" = as given);
// in `overrides` they are left as given (the command line's current folder).
// Checks that the model, target and landmark files exist. All errors: InvalidArgument (or
// ParseError for malformed JSON), message starting with "config: ".
Result<Config> parseConfig(std::string_view text, const std::vector<std::string> &overrides,
                           const std::string &baseDir, const std::string &name = "config");

// Reads FILE, then parseConfig(); a missing file is "config: FILE: cannot read ...".
Result<Config> loadConfig(const std::string &path, const std::vector<std::string> &overrides);

}  // namespace ftd::firmware
