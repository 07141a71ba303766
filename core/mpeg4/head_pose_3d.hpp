#pragma once
// Head pose in 3D: a 3D mean face of the 68 iBUG landmarks fitted to a frame's landmarks under a
// scaled orthographic camera (rotation, image translation, scale), and the frame's feature points
// seen from the front: each point's offset from where the rotated mean face puts it is turned
// back through the rotation. FAPs measured on frontal points no longer see yaw or pitch as a
// lip or brow movement (the 2D similarity of head_pose.hpp removes roll only). A face close to
// the camera (a webcam at arm's length: a few centimetres of depth at 30-60 cm) is not seen
// orthographically; given the camera's focal length, frontalFeaturePoints takes out the
// perspective's first-order share of a turn.
//
// The mean face (kMeanFace3d, mean_face_3d.cpp) is the project's own: made by rigid
// factorisation (factoriseMeanFace, Tomasi-Kanade with the metric upgrade) of dlib's landmarks
// on the three clips fetched at set-up time, by `ftd-mean-face` (tools/ftd_mean_face.cpp).
//
// Coordinates: x to the image's right, y down, z away from the camera (the nose tip has the
// smallest z), in units where the outer eye corners (36, 45) are 100 apart, origin at the
// centroid of the rigid landmarks. Pure functions and constant tables: thread-safe.

#include <array>
#include <vector>

#include "core/common/result.hpp"
#include "core/mpeg4/feature_points.hpp"
#include "core/mpeg4/ibug68.hpp"

namespace ftd::mpeg4 {

struct Point3 {
    double x = 0.0, y = 0.0, z = 0.0;
};
using MeanFace3d = std::array<Point3, kIbugCount>;
extern const MeanFace3d kMeanFace3d;

// The landmarks that move with the head and hardly with expression, on which a pose is fitted:
// the nose (27..35) and the eye corners (36, 39, 42, 45). The face outline is a silhouette
// that slides over the cheek as the head turns, and brows and mouth move with expression.
constexpr std::array<int, 13> kRigidLandmarks = {27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 39, 42, 45};

// The 32 FPs of a 3D face (fromIbug68 is linear in the landmarks, so it maps x, y and z alike).
std::array<Point3, kFpCount> featurePoints3d(const MeanFace3d &face);

// image point = scale * first two rows of (R X) + translation, for a mean-face point X.
struct HeadPose3d {
    double rotation[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  // R, row-major, det +1
    double scale = 1.0;
    Point translation;
    // R = Rz(roll) Ry(yaw) Rx(pitch) in the axes above (radians).
    double yaw = 0.0, pitch = 0.0, roll = 0.0;
    double residual = 0.0;  // RMS image distance of the rigid landmarks, in mean-face units

    Point project(const Point3 &x) const;
    // As MPEG-4 FAPs 48 (head_pitch, positive down), 49 (head_yaw, positive to the face's own
    // left) and 50 (head_roll, positive to its own right: the top of the head moves to the
    // image's left, as head_pose.hpp's headRollFap), in AU (1e-5 rad).
    double pitchFap() const;
    double yawFap() const;
    double rollFap() const;
};

// The horizontal field of view the tools and the tracker assume when not told (60 degrees: a
// common webcam's; a Pi camera module's is 62-66), and the one kTurnSlide was learned with.
constexpr double kDefaultHorizontalFovDegrees = 60.0;
// The widest field of view a setting may give (the config's and the tools' range is 0 to it).
constexpr double kMaxHorizontalFovDegrees = 179.0;

// The focal length, in image pixels, of a camera whose horizontal field of view spans an image
// `imageWidthPx` wide; 0 (no perspective correction) unless both are positive and the field of
// view at most kMaxHorizontalFovDegrees.
double focalLengthPx(double imageWidthPx, double horizontalFovDegrees);

// The pose of `face` (3D points, kMeanFace3d by default) that best explains `landmarks` on the
// rigid landmarks: an affine start made orthonormal, then Gauss-Newton. Fails (Degenerate) on
// non-finite or coincident landmarks.
Result<HeadPose3d> fitHeadPose3d(const IbugLandmarks &landmarks,
                                 const MeanFace3d &face = kMeanFace3d);

// How far each landmark, seen from the front, drifts over the face as the head turns, beyond
// what its mean-face depth explains: per unit tan(yaw), in mean-face units (x, y). dlib places
// a turned face's chin, outer brows and mouth corners where no single rigid depth would (the
// chin follows the jaw's outline towards the centre of the box, the far brow's end slides), so
// a head turn alone moved the jaw-shift and brow FAPs. kTurnSlide is learned with kMeanFace3d
// from the same clips (learnTurnSlide); a frontal FP less tan(yaw) times its slide is what the
// face would show had it not turned. Mirror-symmetric: a landmark's x-slide equals its
// partner's, its y-slide is its partner's negated.
using TurnSlide = std::array<Point, kIbugCount>;
extern const TurnSlide kTurnSlide;

// The 32 FPs of `frame` seen from the front, in the mean face's frame and units: the mean face's
// FP plus the frame's offset from the posed mean face, turned back by the rotation (the offset
// is taken to lie in the face's own x-y plane, as lip, brow and eyelid movements do), less
// tan(yaw) times the FP's slide when `slide` is given (it must have been learned with `face` and
// the same kind of `focalPx`; the tracker passes &kTurnSlide), less the perspective's share of
// the turn when `focalPx` (the camera's focal length, pixels) is > 0.
//
// The perspective: a face at arm's length from a webcam spans a few centimetres of depth at
// 30-60 cm, and as it turns its near half is magnified more than its far half, which the scaled
// orthographic pose cannot explain: on a clip whose face spans a third of the frame a 10-degree
// turn raised one outer brow against the other by a fifth of its range. The face is f / s of its
// own units away (s the pose's scale); a point X that the turn (the yaw) brought nearer by
// dz = X.z - (Ry(yaw) X).z is magnified by about dz * s / f more than the face's origin (taken to
// be on the camera's axis), so the FP less X.xy * dz * s / f is the orthographic view's, to first
// order. In the frontal view dz = 0: an unturned face is not changed. The nod's share is left
// out: the chin's lever is long (dz ~ its height times the pitch) and the fitted pitch moves
// with a wide-open mouth, so taking it out took part of the jaw's opening with it (README).
// Fails (Degenerate) past about 70 degrees of yaw or pitch, where that cannot be inverted.
Result<FeaturePoints> frontalFeaturePoints(const FeaturePoints &frame, const HeadPose3d &pose,
                                           const MeanFace3d &face = kMeanFace3d,
                                           const TurnSlide *slide = nullptr, double focalPx = 0.0);

// The turn slide of `face` from clips of faces (each clip one person's views, in order): per
// clip, each landmark's frontal position (as frontalFeaturePoints makes it, without a slide) is
// regressed on tan(yaw) and tan(pitch) over its views; the yaw slopes are averaged over the
// clips, each clip weighing alike (one long clip would otherwise be the whole model), and made
// mirror-symmetric. Pitch is a covariate only: nods come with expressions (a laugh lifts the
// head), turns do not favour one side. Clips with fewer than 20 views or a yaw spread (sd)
// under 1 degree are skipped; fails (Degenerate) when none is left. `focalPx`, when not empty,
// is each clip's camera (as frontalFeaturePoints'; one per clip, else InvalidArgument): the
// slide is then what the perspective does not explain, to be used with the same correction.
Result<TurnSlide> learnTurnSlide(const std::vector<std::vector<IbugLandmarks>> &clips,
                                 const MeanFace3d &face, const std::vector<double> &focalPx = {});

// Rigid factorisation (Tomasi-Kanade, scaled orthographic, with the metric upgrade) of many
// views of faces: the 3D shape whose rotations and scalings best explain them all, oriented so
// that the views' mean rotation is frontal, mirrored symmetric, scaled and centred as
// kMeanFace3d. Requires at least 3 views with some rotation between them; fails (Degenerate)
// when they do not constrain a shape.
Result<MeanFace3d> factoriseMeanFace(const std::vector<IbugLandmarks> &views);

}  // namespace ftd::mpeg4
