#pragma once
// What drives ftd-synth's avatar, frame by frame: the FAPs and the head's pose, from a .fap file
// or measured on a performer video (dlib on every frame, the head's pose taken out as --pose
// says), with the performer's frames (the mouth interior, the follow report, the sheet).
// Not thread-safe: fapsFromVideo uses the landmarker it is given.

#include <optional>
#include <string>
#include <vector>

#include "core/common/result.hpp"
#include "core/face/face_landmarker.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/synth/synthesizer.hpp"
#include "tools/synth/command_line.hpp"

namespace ftd::tools {

struct DrivingFaps {
    std::vector<mpeg4::FapVector> faps;  // per output frame
    std::vector<synth::HeadPose> heads;  // per output frame: the head's roll, yaw and pitch
    std::vector<int> frameOf;            // per output frame: its index into `performer`, or -1
    // per output frame: the performer's face was found on this very frame (false where it was
    // lost and frameOf holds the last frame with one, the FAPs easing to rest)
    std::vector<bool> faceFound;
    std::vector<synth::PerformerFrame> performer;           // the video's frames with a face
    std::optional<synth::PerformerFrame> performerNeutral;  // a video's neutral frame
    mpeg4::Fapus performerFapus{};                          // measured on it
    double fps = 25;                                        // of the output frames
    int neutralRow = 0;     // the output frame at rest (the video's neutral, the file's calmest)
    int poseFallbacks = 0;  // frames a 3D pose removal measured in 2D (no landmarks, turned far)
    std::vector<std::string> warnings;
};

// The frames of a .fap file (its first `firstFrames` when > 0); the neutral row is the frame
// whose FAPs move the target (its FAPUs) the least. Errors name the file.
Result<DrivingFaps> fapsFromFile(const std::string &path, int firstFrames,
                                 const mpeg4::Fapus &target);

// A performer video: every `stride`-th frame from its neutral (SynthSettings::neutralFrame, or
// the clip's best), FAPs with the head's pose taken out (poseRemoval, fovDegrees); where the face
// is lost the FAPs ease to rest over half a second, as the daemon's do. Errors name the video.
Result<DrivingFaps> fapsFromVideo(const std::string &path, const SynthSettings &s,
                                  face::FaceLandmarker &landmarker);

}  // namespace ftd::tools
