#pragma once
// FaceTracker: live tracking of the 32 MPEG-4 feature points of one visitor, from camera frames
// to a clean FAP stream. The performer's side of the kiosk.
//
// Per frame (process()):
//  - No face held (Searching): dlib's HOG detector runs on the frame downscaled to at most
//    SearchConfig::searchWidth pixels; of several faces one is picked (largest or most central)
//    and fitted with the 68-point predictor. The tracker then stays with that face.
//  - A face held: the predictor is fitted in a box derived from the previous frame's landmarks
//    (with a learnt correction that keeps it where the detector would put it: the predictor
//    depends on the box, FINDINGS.md pitfall 9). Every TrackingConfig::verifyEvery frames, and at
//    once when the fit looks wrong (an implausible shape, a jump, a non-rigid burst), the
//    detector re-checks the tracked box on a small crop; a frame the detector does not confirm
//    is poor, and a full-frame detection tries to re-seed the box. After QualityConfig::lostAfter
//    poor frames in a row the face is lost and no FAPs come from it.
//  - Each acquisition is a visitor: the first one, or after a loss one whose identity signature
//    (face build, not expression) differs from the last visitor's, or who returns after
//    IdentityConfig::forgetAfterSeconds, is calibrated afresh (NeutralCalibrator: a neutral
//    from the least expressive frames at once, then a median over the first seconds, robust to
//    arriving smiling or talking). FAPUs come from that neutral, blended between refinements.
//    A face whose colours change at once (face_appearance.hpp: a cut, a hand-over) is a new
//    visitor too, even when the box never lost it.
//  - FAPs (31 product FAPs plus head pitch, yaw and roll, FAPs 48-50) are extracted against the
//    neutral after head pose removal (PoseConfig: a 3D mean face by default), clamped into their plausible range (fap_limits.hpp) and smoothed by a One
//    Euro filter per FAP.
//
// The tracker does not know how frames arrive (camera, file, test): it takes a cv::Mat and a
// timestamp and returns a TrackResult. Pure computation: no I/O, no threads, no global state.
// Not thread-safe: one thread calls process().

#include <limits>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/face/face_landmarker.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/mpeg4/feature_points.hpp"
#include "core/mpeg4/head_pose_3d.hpp"
#include "core/mpeg4/ibug68.hpp"
#include "core/track/face_shape.hpp"
#include "core/track/neutral_calibrator.hpp"
#include "core/track/one_euro.hpp"

namespace ftd::track {

enum class FacePick {
    Largest,      // the detection with the largest box
    MostCentral,  // the detection whose centre is nearest the frame's centre
};

struct SearchConfig {
    // Full-frame detection runs on the frame downscaled to at most this width (px): 320 makes a
    // 640x480 frame 320x240, where dlib finds faces from about 70 px, i.e. 140 px in the frame.
    double searchWidth = 320.0;
    int searchEvery = 1;  // frames between full-frame detections while no face is held
    FacePick pick = FacePick::Largest;
};

struct TrackingConfig {
    int verifyEvery = 5;          // N: frames between detector re-checks of the tracked box
    double verifyFaceSize = 90.0; // the re-check crop is scaled so the tracked box is this wide
    double verifyMargin = 1.6;    // the re-check crop's side, in tracked box sides
    double verifyThreshold = -1.0;  // detector candidates scoring at least this are considered
    double boxLearning = 0.3;     // weight of each new detection in the box correction
    double reseedIoU = 0.5;       // a detection overlapping the tracked box less replaces it
    // Smaller faces are fitted on a crop resampled to this box width for sub-pixel landmarks
    // (FitOptions::minBoxSide); 0 fits the frame as it is.
    double fitBoxSide = 400.0;
};

struct QualityConfig {
    // Thresholds on the signals of FrameQuality. A shape further than maxShapeResidual from the
    // mean face is poor outright; the other three trigger an immediate detector re-check.
    // Measured on the six clips (every frame tracked): residual 0.025 to 0.157, non-rigid change
    // up to 0.062, jump up to 0.2 (cap12 leaning in), re-check scores 0.61 to 2.6. Under the
    // synthetic hand the predictor still returned face-like shapes (residual 0.04 to 0.13):
    // the detector is what tells, it found no candidate above -1 on the covered face.
    double maxShapeResidual = 0.22;
    double maxNonRigidChange = 0.06;
    double maxJump = 0.25;
    double minDetectorScore = -0.4;  // a re-check scoring below this (or finding nothing) is poor
    int lostAfter = 5;               // K: poor frames in a row after which the face is lost
};

struct IdentityConfig {
    int probeFrames = 15;       // good frames after a re-acquisition, compared with the visitor
    int sampleEvery = 5;        // the visitor's good frames kept as references: one in this many
    int referenceSamples = 100; // at most this many (20 s of a visitor at 25 fps)
    int nearestInYaw = 5;       // the probe is compared with this many references nearest in yaw
    // Mean signature distance to them up to which it is the same visitor. Between the same
    // person's median 0.03 and two people's 0.056 (face_shape.hpp), on the side of
    // recalibrating: a needless recalibration costs a second without FAPs, a missed new visitor
    // costs FAPs measured against someone else's neutral.
    double maxDistance = 0.045;
    double forgetAfterSeconds = 30.0;  // lost longer than this: a new visitor without asking
    // Appearance (face_appearance.hpp): a face whose colours differ from the visitor's for
    // appearanceFrames good frames in a row is a new visitor, lost or not (a cut, a hand-over).
    // The visitor's histogram follows slow changes (lighting) with appearanceLearning per frame.
    bool appearance = true;
    double maxAppearanceDistance = 0.35;
    int appearanceFrames = 3;
    double appearanceLearning = 0.05;
};

struct SmoothingConfig {
    bool enabled = true;
    // FAP values are in FAPU (about 1/1024 of a face distance): still-face jitter is a few
    // FAPU, expressions move a few hundred FAPU in a fraction of a second.
    OneEuroParams faps{1.0, 0.01, 1.0};
    OneEuroParams headRoll{1.0, 0.0005, 1.0};  // AU (1e-5 rad)
    // A new neutral (a refinement) is blended in with this time constant, so that the FAPs
    // drift to the refined values instead of jumping (the quick neutral changes often at first).
    double neutralBlendSeconds = 0.5;
};

enum class PoseModel {
    Similarity2d,  // translation, scale and roll in the image (head_pose.hpp): yaw and pitch leak
    MeanFace3d,    // the 3D mean face fitted per frame, FPs seen from the front (head_pose_3d.hpp)
};

struct PoseConfig {
    PoseModel model = PoseModel::MeanFace3d;
    // With MeanFace3d, frames turned further than this are not offered to the neutral
    // calibration (their frontal FPs are less accurate); they still give FAPs.
    double maxCalibrationYawDegrees = 20.0;
    double maxCalibrationPitchDegrees = 20.0;
    // With MeanFace3d, the frontal FPs less the landmarks' learned turn slide (mpeg4::kTurnSlide):
    // off, a head turn alone moves the jaw-shift, brow and mouth-corner FAPs (README, "yaw leak").
    bool turnSlide = true;
    // With MeanFace3d, the camera's horizontal field of view across the frame, for the frontal
    // FPs' perspective correction (mpeg4::frontalFeaturePoints; 0: none, an orthographic camera).
    // A clip cropped around the face has a narrower one than its camera had.
    double horizontalFovDegrees = mpeg4::kDefaultHorizontalFovDegrees;
};

struct TrackerConfig {
    SearchConfig search;
    PoseConfig pose;
    TrackingConfig tracking;
    QualityConfig quality;
    CalibrationConfig calibration;
    IdentityConfig identity;
    SmoothingConfig smoothing;
};

enum class TrackState {
    Searching,  // no face held
    Tracking,   // a face is held and this frame's fit is good
    Uncertain,  // a face is held but this frame's fit is poor (fewer than lostAfter in a row)
    Lost,       // this frame was the lostAfter-th poor one: the face is dropped
};
const char *toString(TrackState state);

enum class CalibrationPhase {
    None,         // no visitor yet
    Identifying,  // re-acquired: comparing with the last visitor (no FAPs meanwhile)
    Collecting,   // a new visitor: gathering frames for a first neutral (no FAPs yet)
    Provisional,  // a neutral from the first second; refined while the window fills
    Final,        // the visitor's neutral is settled
};
const char *toString(CalibrationPhase phase);

// Signals that judged this frame's fit (NaN when not measured).
struct FrameQuality {
    static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    double shapeResidual = kNaN;   // distance from the mean face (face_shape.hpp)
    double nonRigidChange = kNaN;  // since the last good frame
    double jump = kNaN;            // centroid displacement since the last good frame, eye distances
    bool checked = false;          // the detector re-checked the tracked box this frame
    double detectorScore = kNaN;   // its best score near the box; -inf when it found nothing
    bool poor = false;
    int poorRun = 0;         // poor frames in a row, this one included
};

struct TrackResult {
    double timestamp = 0.0;
    TrackState state = TrackState::Searching;
    bool hasFace() const { return state == TrackState::Tracking || state == TrackState::Uncertain; }

    // Valid when a fit was made (hasFace() or Lost): the box the predictor used, its 68
    // landmarks and the 32 FPs, in the frame's pixel coordinates.
    cv::Rect2d box;
    mpeg4::IbugLandmarks landmarks{};
    mpeg4::FeaturePoints fps;
    FrameQuality quality;

    bool searched = false;  // a full-frame detection ran this frame
    int facesSeen = 0;      // faces it found
    bool acquired = false;  // a face was acquired this frame
    bool reseeded = false;  // a detection replaced the tracked box this frame

    CalibrationPhase calibration = CalibrationPhase::None;
    int visitor = 0;          // 1 for the first visitor, +1 for each new one
    bool newVisitor = false;  // this frame started a visitor (a calibration from scratch)
    // When an identification ended this frame: the probe's distance to the visitor (else NaN).
    double identityDistance = std::numeric_limits<double>::quiet_NaN();
    // This good frame's face histogram against the visitor's (NaN when not compared).
    double appearanceDistance = std::numeric_limits<double>::quiet_NaN();

    // FAPs: only from a well-tracked (Tracking) frame of a calibrated visitor.
    bool hasFaps = false;
    mpeg4::FapVector faps{};     // smoothed (raw when smoothing is disabled)
    mpeg4::FapVector rawFaps{};  // before smoothing, after clamping
    mpeg4::Fapus fapus{};  // the units the FAPs are in: the visitor's neutral (as it is blended in)
    int clampedFaps = 0;         // raw FAPs that were outside their plausible range (clamped)
    double headRoll = 0.0;       // FAP 50 (AU), smoothed
    double rawHeadRoll = 0.0;
    // FAPs 48 (head_pitch) and 49 (head_yaw), AU, smoothed; with PoseModel::MeanFace3d only.
    bool hasHeadPitchYaw = false;
    double headPitch = 0.0, headYaw = 0.0;
    double rawHeadPitch = 0.0, rawHeadYaw = 0.0;
};

class FaceTracker {
public:
    // `landmarker` is not owned and must outlive the tracker; the tracker uses it exclusively
    // while process() runs (FaceLandmarker is not thread-safe).
    explicit FaceTracker(face::FaceLandmarker &landmarker, const TrackerConfig &config = {});

    // One frame: 8-bit grey, BGR or BGRA, any size; timestampSeconds increasing (the One Euro
    // filters use it). Fails (InvalidArgument) on an empty frame, another pixel type, or a
    // timestamp that is not finite; the tracker's state is then unchanged.
    Result<TrackResult> process(const cv::Mat &frame, double timestampSeconds);

    // Forgets the face and the visitor.
    void reset();

    const TrackerConfig &config() const { return config_; }
    // The current visitor's calibration (its neutral and FAPUs when hasNeutral()).
    const NeutralCalibrator &calibrator() const { return calibrator_; }
    // The neutral the FAPs were last measured against: the calibrator's, blended in over
    // SmoothingConfig::neutralBlendSeconds (in the calibrator's reference pose). Meaningful once
    // a frame had FAPs.
    const mpeg4::FeaturePoints &drivenNeutral() const { return drivenNeutral_; }
    // FAP values clamped into their plausible range since construction (reset() keeps it).
    long clampedFapsTotal() const { return clampedTotal_; }

private:
    struct Correction {
        double dx = 0.0, dy = 0.0;  // detector box centre minus landmark box centre, in sides
        double logScale = 0.0;      // log(detector side / landmark side)
    };
    struct Check {
        bool found = false;
        double score = 0.0;
        cv::Rect2d box;
    };

    void search(const cv::Mat &grey, TrackResult &out);
    void track(const cv::Mat &grey, TrackResult &out);
    void acquire(const cv::Mat &grey, const cv::Rect2d &box, TrackResult &out);
    Check recheck(const cv::Mat &grey, const cv::Rect2d &box);
    void measure(const mpeg4::IbugLandmarks &lm, FrameQuality &q) const;
    void learnCorrection(const cv::Rect2d &detection, const mpeg4::IbugLandmarks &lm, bool first);
    cv::Rect2d boxFor(const mpeg4::IbugLandmarks &lm) const;
    std::vector<face::FaceBox> detectFullFrame(const cv::Mat &grey);
    // Makes grey_ valid over `area` (and whatever it already was valid over). A colour frame is
    // converted to grey only where the tracker reads it: the fit's region and the re-check's
    // crop while tracking, the whole frame for a full-frame search.
    void needGrey(const cv::Rect &area);
    mpeg4::IbugLandmarks fitAt(const cv::Mat &grey, const cv::Rect2d &box);
    void startVisitor(TrackResult &out);
    void resetFilters();
    void updateVisitor(const cv::Mat &frame, TrackResult &out);
    // True when the appearance says this good frame shows someone else than the visitor.
    bool appearanceChanged(const cv::Mat &frame, TrackResult &out);

    face::FaceLandmarker &landmarker_;
    TrackerConfig config_;
    cv::Mat grey_, checkCrop_;  // per-frame scratch, reused (no allocation while the size holds)
    const cv::Mat *colour_ = nullptr;  // this frame, while grey_ is converted from it on demand
    cv::Rect greyValid_;               // where grey_ holds this frame's grey

    bool held_ = false;
    mpeg4::IbugLandmarks lastGood_{};
    Correction correction_;
    int poorRun_ = 0;
    int sinceCheck_ = 0;
    long frame_ = 0;
    long lastSearch_ = -1'000'000;
    double lastTimestamp_ = 0.0;
    std::optional<double> lostAt_;

    int visitor_ = 0;
    CalibrationPhase phase_ = CalibrationPhase::None;
    NeutralCalibrator calibrator_;
    struct Sample {
        IdentitySignature signature;
        double yaw = 0.0;
    };
    double identityDistanceToVisitor(const IdentitySignature &probe, double yaw) const;

    std::vector<Sample> visitorSamples_;  // references of the current visitor
    long visitorFrames_ = 0;              // good frames of the visitor seen (for sampleEvery)
    std::vector<IdentitySignature> probe_;  // signatures while Identifying
    std::vector<double> probeYaw_;

    // The neutral and FAPUs the FAPs are measured against: the calibrator's, eased (see
    // SmoothingConfig::neutralBlendSeconds).
    void blendNeutral(double timestamp);
    bool haveDriven_ = false;
    mpeg4::FeaturePoints drivenNeutral_;
    mpeg4::Fapus drivenFapus_;
    double drivenAt_ = 0.0;
    long clampedTotal_ = 0;
    cv::Mat visitorHistogram_;  // the visitor's face histogram, empty before the first
    int appearanceRun_ = 0;     // good frames in a row that looked like someone else

    OneEuroBank<mpeg4::kProductFapCount> fapFilter_;
    OneEuroFilter rollFilter_, pitchFilter_, yawFilter_;
};

}  // namespace ftd::track
