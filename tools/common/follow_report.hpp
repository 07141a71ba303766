#pragma once
// The follow report: does the avatar do what the performer does? Both videos are measured the
// same way, frame by frame, with dlib's detector and 68-point fit run afresh on every frame (no
// tracking, no smoothing: nothing carried from one frame to the next can flatter the result), and
// each face's features (core/face/face_features.hpp) are compared: Pearson r and gain per feature.
//
// FollowRecorder collects pairs of frames as a tool produces or reads them and writes, into a
// folder, follow.json (the numbers), follow.png (performer and avatar per feature over time, each
// centred on its median) and follow_sheet.png (performer | avatar at the most expressive frames).
// Used by ftd-synth --report and ftd-eval --follow. Not thread-safe; it borrows the landmarker.

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/face/face_features.hpp"
#include "core/face/face_landmarker.hpp"

namespace ftd::tools {

// One face measured in one frame, found afresh: the largest face the HOG detector finds at the
// first of `scales` that finds one (the scale that last worked is tried first: it changes the
// cost, not the result of a frame where only one scale finds the face).
class FaceMeter {
public:
    FaceMeter(face::FaceLandmarker &landmarker, std::vector<double> scales);
    // nullopt when no face is found. `box` (optional) receives the face's landmark bounding box.
    // `within` (optional, frame coordinates) limits where the detector looks: a portrait's face
    // cannot leave the region synthesis may change, and searching only there costs a fraction
    // of a whole large canvas. The fit itself always sees the whole frame.
    std::optional<face::FeatureVector> measure(const cv::Mat &frame, cv::Rect *box = nullptr,
                                               const cv::Rect &within = {});

private:
    face::FaceLandmarker *landmarker_;
    std::vector<double> scales_;
};

class FollowRecorder {
public:
    // `performer` and `avatar` may be the same meter object (they hold no per-face state).
    FollowRecorder(FaceMeter &performer, FaceMeter &avatar) : performer_(&performer), avatar_(&avatar) {}

    // Measures one pair of frames (8-bit BGR) and keeps small thumbnails for the sheet;
    // `avatarWithin` as FaceMeter::measure's `within`. `asked` (optional): the avatar's features
    // as its synthesiser moved its FPs (face::featuresOfFps), which splits each gain in two: from
    // the performer to what was asked (the FAPs, their units, the response gains) and from that
    // to what the meter reads off the avatar (the render, and dlib's reading of it).
    // An empty `performerFrame` is a frame where the performer's face was lost (the avatar
    // easing to rest): the avatar is measured and kept in the series, the pair left out of every
    // r and gain (a held performer frame measured in its place would be a frozen performer
    // against a moving avatar).
    void add(const cv::Mat &performerFrame, const cv::Mat &avatarFrame, const cv::Rect &avatarWithin = {},
             std::optional<face::FeatureVector> asked = std::nullopt);

    // The performer's rest (neutral) frame, an index into the frames added so far or later. The
    // sheet then opens with it and picks the frames furthest from it; without it, from the
    // performer's median, which on a clip that smiles most of the time picks its calm frames.
    void setRest(std::size_t frame) { rest_ = frame; }

    std::size_t frames() const { return p_.size(); }
    std::array<face::FollowStat, face::kFeatureCount> stats() const { return face::followStats(p_, a_); }

    // Writes follow.json, follow.png and follow_sheet.png into `dir` (created if missing) and
    // returns the JSON written. Fails (IoError) naming the file that could not be written.
    Result<nlohmann::json> write(const std::string &dir, const nlohmann::json &about) const;

    // The stats as a table, one line per feature (for a terminal).
    std::string table() const;

private:
    // Each gain in two, performer -> asked and asked -> avatar; nullopt when add() was never
    // given what the synthesis asked.
    struct Split {
        std::array<face::FollowStat, face::kFeatureCount> asked, read;
    };
    std::optional<Split> split() const;

    FaceMeter *performer_, *avatar_;
    std::vector<std::optional<face::FeatureVector>> p_, a_, asked_;
    std::vector<cv::Mat> thumbsP_, thumbsA_;
    std::optional<std::size_t> rest_;
};

}  // namespace ftd::tools
