#pragma once
// A performer clip read for learning: frames decoded, FPs found (dlib, or an annotation file,
// which wins when given), key-frames chosen, and the neutral frame chosen and checked.
// Used by ftd-train and ftd-eval. Not thread-safe.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/common/result.hpp"
#include "core/face/face_landmarker.hpp"
#include "core/ftd/trainer.hpp"
#include "core/mpeg4/ibug68.hpp"

namespace ftd::tools {

struct ClipOptions {
    std::string annotations;          // CSV or JSON per-frame FPs; empty: use dlib
    std::optional<int> neutralFrame;  // clip frame number; nullopt: frame 0, or a better one
    int stride = 1;                   // take every stride-th frame
    int maxFrames = 1200;             // then at most this many key-frames
    int firstFrames = 0;              // > 0: read only the clip's first N frames
    std::string select = "time";      // "time": spread over the clip; "fap": over FAP space
    double detectScale = 1.0;         // HOG detection runs at this scale of the frame
    bool progress = true;
};

struct PerformerClip {
    std::string path;
    double fps = 0;
    int decoded = 0;   // frames read from the clip (after stride)
    int lastDecoded = -1;  // the clip frame number of the last of them
    int noFace = 0;    // frames skipped for want of a face
    texture::TrainingFrame neutral;
    std::vector<texture::TrainingFrame> frames;   // key-frames, neutral included, in clip order
    // dlib's 68 landmarks of each frame it fitted (all of them, not only the key-frames), by clip
    // frame number; empty when the FPs came from annotations.
    std::map<int, mpeg4::IbugLandmarks> landmarks;
    std::vector<std::string> warnings;        // e.g. the neutral does not look neutral
};

// `landmarker` may be null when options.annotations is given.
Result<PerformerClip> loadPerformerClip(const std::string &path, const ClipOptions &options,
                                        face::FaceLandmarker *landmarker);

// dlib's landmark model, opened from a path, with the error naming the path.
Result<face::FaceLandmarker> openLandmarker(const std::string &path);

// Per-frame FPs from a CSV (header: frame,2.1.x,2.1.y,...) or JSON file
// ({"frames":[{"frame":0,"points":{"2.1":[x,y],...}}]}), keyed by frame number.
Result<std::vector<std::pair<int, mpeg4::FeaturePoints>>> readAnnotations(const std::string &path);

}  // namespace ftd::tools
