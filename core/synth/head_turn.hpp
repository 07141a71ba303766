#pragma once
// The avatar's head motion: the portrait's face turned in 3D by the performer's head pose (roll,
// yaw, pitch) and projected back orthographically, so that the one per-frame warp (target_warp.hpp)
// shows a nod, a shake and a tilt.
//
// Depth. A portrait has none, so each control point takes the project's 3D mean face's
// (mpeg4::kMeanFace3d), scaled to the portrait's face: an FP its mean-face FP's depth; a forehead
// or cheek point (no mean-face counterpart) the inverse-distance-weighted depth of the 4 nearest
// mean-face landmarks. With the portrait's landmarks, the mean face is first turned by the
// portrait's own yaw (mpeg4::fitHeadPose3d), and each depth is the turned face's, away from the
// camera, interpolated among the portrait's landmarks: a three-quarter portrait's far cheek is
// deeper than its near one, and a turn moves each side by its own depth. The performer's turns
// are about the portrait head's own axes (its yaw and roll), so a tilted portrait shakes its head
// about its own neck and nods about its own ear-to-ear axis. Without them (a
// portrait given by its FPs) the face is taken as frontal: the mean face's frontal x-y, where the
// portrait's points are mapped by the similarity that fits its stable FPs onto the mean face's.
// A frontal depth on a three-quarter portrait (s10, the Girl with a Pearl Earring, 28 degrees of
// yaw in the mean face's measure; the frontal portraits of ../shared/data 0.7-9) turned the near
// cheek as deep as the far one.
// Why the mean face's depth, not an anthropometric one: the tracker measures the performer's
// angles with this same mean face, whose depth is about twice a real face's, so its angles are
// about half the true ones; what the fit matches is the image displacement, depth * sin(angle).
// Turning points of the same depth by the same angle gives that displacement back (the nose
// crosses the face as many eye distances as the performer's did); a real depth would halve it.
// The cost: the foreshortening (cos of the smaller angle) is less than the performer's.
//
// Pivot. In x-y the point between the nose base (9.15) and the chin (2.1), as for the roll. Its
// depth only shifts the turned face as a whole, so it is chosen for what the composite shows
// (the face is blended over the unmoved portrait, and a contour that moves shows twice): for
// the image's x (yaw) it is the mean of the forehead and cheek points', the face's rim, so the
// cheeks' outline stays about where it is and the features slide within it; for the image's y
// (pitch) it is the chin's, so a nod keeps the chin on the neck (with the rim's depth a nod up
// lifted the chin off the portrait's own and showed a second chin line on five of seven
// portraits). Either way it is one rigid 3D turn of every face point plus one translation. The
// far anchors never move: hair and background around the face do not shear.
//
// Pure values: thread-safe to read.

#include <vector>

#include "core/common/point.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/feature_points.hpp"
#include "core/mpeg4/ibug68.hpp"

namespace ftd::synth {

// The performer's head for the avatar's head motion. Radians, in mpeg4::HeadPose3d's axes (x to
// the image's right, y down, z away from the camera); the face is turned by
// R = Rz(roll) Ry(yaw) Rx(pitch), as HeadPose3d's rotation.
struct HeadPose {
    double roll = 0;   // positive turns x towards y: a clockwise tilt on screen
    double yaw = 0;    // positive moves the nose to the image's left: the face turns to its own right
    double pitch = 0;  // positive moves the nose down: a nod
    // From MPEG-4 FAPs 48 (head_pitch, positive down), 49 (head_yaw, positive to the face's own
    // left) and 50 (head_roll, positive to its own right), in AU, as the tracker reports them
    // (mpeg4::HeadPose3d::pitchFap and so on; removePose's headRollFap for the roll).
    static HeadPose fromFaps(double pitchAu, double yawAu, double rollAu) {
        return {-rollAu * mpeg4::Fapus::kAu, -yawAu * mpeg4::Fapus::kAu, pitchAu * mpeg4::Fapus::kAu};
    }
    static HeadPose fromHeadRollFap(double au) { return fromFaps(0, 0, au); }
    bool still() const { return roll == 0 && yaw == 0 && pitch == 0; }
};

// The head shown when no face drives it, `dt` seconds after `shown`: each angle decays
// exponentially towards the front and upright, about 95% of the way within `easeSeconds` (the
// FAPs' easing in the daemon). Requires dt >= 0; easeSeconds <= 1 ms counts as 1 ms.
HeadPose easedToRest(const HeadPose &shown, double dt, double easeSeconds);

struct Point3d {
    double x = 0, y = 0, z = 0;
};

// The visitor's head at rest, so that the avatar shows turns from it rather than the camera's
// angle on the visitor: a camera above or below the screen, or off to a side, sees a visitor
// who looks at the screen pitched or turned (the tracker's pitch medians over whole clips run
// from -7.4 to +7.5 degrees, its yaw medians from -3.0 to +2.2), and the portrait would stare up,
// down or aside the whole visit. The rest is the median of the visitor's last `window` poses,
// each angle on its own, so turns that come and go leave it where the visitor mostly looks.
// Not thread-safe (it keeps the window).
class HeadRest {
public:
    explicit HeadRest(std::size_t window = 900);  // 30 s at 30 frames/s
    void reset();  // a new visitor
    // Adds `absolute` to the window and returns it less the rest pose (the window's median,
    // this frame included: the first frame of a visitor is at rest).
    HeadPose relative(const HeadPose &absolute);
    std::size_t size() const { return roll_.size(); }

private:
    std::size_t window_;
    std::vector<double> roll_, yaw_, pitch_, scratch_;
    std::size_t next_ = 0;
};

class HeadTurn {
public:
    // `fps` a neutral face's FPs and `control` its texture::neutralControlPoints (image
    // coordinates); `landmarks` (optional, borrowed for the call) its 68 landmarks, to which its
    // own 3D pose is fitted. If its stable FPs coincide (not after enrolTarget), every depth is
    // 0: yaw and pitch then only foreshorten.
    HeadTurn(const mpeg4::FeaturePoints &fps, const std::vector<Point> &control,
             const mpeg4::IbugLandmarks *landmarks = nullptr);

    // Per control point, pixels away from the camera (the nose tip smallest); the far anchors
    // have the pivot's.
    const std::vector<double> &depth() const { return depth_; }
    // The pivot: x, y, and the depth for the image's x (the rim's); pitchDepth() the depth for
    // the image's y (the chin's).
    const Point3d &pivot() const { return pivot_; }
    double pitchDepth() const { return pitchDepth_; }

    // `points` (control-point order, e.g. the control points moved by the FAPs) with every point
    // but the far anchors turned by `pose` about the pivot, at its neutral depth, and projected
    // orthographically: x' = px + R00 dx + R01 dy + R02 (z - pz),
    // y' = py + R10 dx + R11 dy + R12 (z - pitchDepth()), (dx, dy) = point - pivot, where R is
    // the pose's rotation about the portrait's own axes: O R O^T for a portrait posed
    // O = Rz(q) Ry(t), its own roll q and yaw t (for q != 0 the two pivot depths are taken along
    // the face's own across and down: the same shape, the face shifted as a tilted one would be).
    std::vector<Point> turned(const std::vector<Point> &points, const HeadPose &pose) const;
    // The portrait's own yaw (radians; 0 when it is taken as frontal) and roll (radians, as
    // HeadPose::roll: from the 3D fit with landmarks, else from the eye line's similarity).
    double ownYaw() const { return ownYaw_; }
    double ownRoll() const { return ownRoll_; }

private:
    std::vector<double> depth_;
    double ownYaw_ = 0;  // the portrait's own yaw (radians; 0 when taken as frontal)
    double ownRoll_ = 0;
    Point3d pivot_;
    double pitchDepth_ = 0;
};

}  // namespace ftd::synth
