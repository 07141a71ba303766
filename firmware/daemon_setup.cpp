// The daemon's set-up, apart from its threads: the operator's token, the portraits to choose
// from, the banner per state, and loadSetup() (the model, the portrait, the tracker and the
// renderer, loaded before the daemon starts or while it runs on, for a reload).
#include "firmware/daemon.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "drivers/files/file_io.hpp"
#include "firmware/log.hpp"

namespace ftd::firmware {
namespace {

track::TrackerConfig trackerConfig(const TrackerSettings &s) {
    track::TrackerConfig c;
    c.tracking.verifyEvery = s.redetectEvery;
    c.quality.lostAfter = s.lostAfter;
    c.search.searchWidth = s.searchWidth;
    c.search.pick = s.pick == "central" ? track::FacePick::MostCentral : track::FacePick::Largest;
    c.smoothing.enabled = s.smoothing;
    c.pose.horizontalFovDegrees = s.fovDegrees;
    return c;
}

}  // namespace

// The operator's token: the first line of http.control_token_file, trimmed. Short ones are
// refused: the controls are reachable from the network.
Result<std::string> readControlToken(const std::string &path) {
    auto text = drivers::readFile(path);
    if (!text) return makeError(ErrorCode::NotFound, "http.control_token_file: " + path + ": " + text.error().message);
    std::string token = text->substr(0, text->find('\n'));
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) token.pop_back();
    while (!token.empty() && std::isspace(static_cast<unsigned char>(token.front()))) token.erase(0, 1);
    if (token.size() < 16) {
        return makeError(ErrorCode::InvalidArgument,
                         "http.control_token_file: " + path + ": the token (its first line) must "
                         "have at least 16 characters, has " + std::to_string(token.size()));
    }
    return token;
}

std::vector<std::string> listPortraits(const std::string &dir) {
    std::vector<std::string> names;
    std::error_code ec;
    for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const std::string name = it->path().filename().string();
        std::string ext = it->path().extension().string();
        for (char &c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        std::error_code fe;
        if (name.empty() || name[0] == '.' || !it->is_regular_file(fe)) continue;
        if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".webp" ||
            ext == ".tif" || ext == ".tiff") {
            names.push_back(name);
        }
    }
    std::sort(names.begin(), names.end());
    if (names.size() > 500) names.resize(500);
    return names;
}

std::string portraitsDir(const AvatarSettings &avatar) {
    if (!avatar.targetsDir.empty()) return avatar.targetsDir;
    const std::string parent = std::filesystem::path(avatar.target).parent_path().string();
    return parent.empty() ? "." : parent;
}

const char *visitorBanner(DeviceState state) {
    switch (state) {
        case DeviceState::Waiting: return "Look at the camera";
        case DeviceState::Calibrating: return "Hold still, with a neutral face...";
        case DeviceState::FaceLost: return "Look at the camera";
        case DeviceState::SourceLost: return "The camera is away - back soon";
        case DeviceState::Starting: return "Starting...";
        case DeviceState::Driving:
        case DeviceState::Stopping: return "";
    }
    return "";
}

Result<Setup> loadSetup(const Config &config, const RendererFactory &factory) {
    Setup s;
    if (auto ready = drivers::waitForInput(config.tracker.landmarks); !ready)
        return makeError(ready.error().code, "tracker.landmarks: " + ready.error().message);
    std::ifstream in(config.tracker.landmarks, std::ios::binary);
    if (!in) {
        return makeError(ErrorCode::NotFound,
                         "tracker.landmarks: cannot read " + config.tracker.landmarks);
    }
    auto landmarker = face::FaceLandmarker::create(in, config.tracker.landmarks);
    if (!landmarker) return landmarker.error();
    s.landmarker = std::make_unique<face::FaceLandmarker>(std::move(*landmarker));
    auto renderer = factory(config.avatar, *s.landmarker);
    if (!renderer) return renderer.error();
    s.renderer = std::move(*renderer);
    s.tracker = std::make_unique<track::FaceTracker>(*s.landmarker, trackerConfig(config.tracker));
    s.easeSeconds = config.avatar.easeSeconds;
    return s;
}

}  // namespace ftd::firmware
