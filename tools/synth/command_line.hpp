#pragma once
// ftd-synth's command line: the options it declares, and what they set beyond the paths (the
// synthesis's options, the enrolment's, how the input is read), each checked with a message
// that names the option and the value. Not thread-safe (cli::Parser is not); used once, at
// start-up.

#include <optional>
#include <string>

#include "common/cli/cli.hpp"
#include "core/common/result.hpp"
#include "core/mpeg4/pose_free_faps.hpp"
#include "core/synth/synthesizer.hpp"
#include "drivers/files/image_file.hpp"

namespace ftd::tools {

// What the options set beyond the paths (which the program reads off the parser).
struct SynthSettings {
    synth::SynthOptions opts;
    synth::EnrolOptions enrol;
    int sheetRows = 7;    // rows of the Fig. 6 sheet
    int firstFrames = 0;  // > 0: only the input's first N frames
    int stride = 1;       // every N-th frame of the driving video
    mpeg4::PoseRemoval poseRemoval = mpeg4::PoseRemoval::MeanFace3dSlide;
    double fovDegrees = 0;  // the performer camera's, for the perspective correction
    std::optional<int> neutralFrame;
    double outFps = 0;  // an output video's frame rate; 0: the input's
    drivers::ImageLimits targetLimits;
    long maxModelMb = 512;
};

// A parser with ftd-synth's synopsis, description and options (and their defaults).
cli::Parser synthParser();

// The settings of a command line that `args` (from synthParser()) has parsed. An error
// (ErrorCode::InvalidArgument; the caller exits with its usage status) when a required option
// is missing, a value is malformed or out of range, or two options contradict each other.
Result<SynthSettings> synthSettings(const cli::Parser &args);

}  // namespace ftd::tools
