#pragma once
// Closing eyelids on a target whose portrait has its eyes open.
//
// The warp can only compress an eye as its lid comes down: the iris and the white are squeezed
// into a band and the lid's fold and crease slide down over them, which a viewer (and dlib's
// landmarker: a blink measured as a wider eye, r -0.5 on d14 x Mona Lisa) reads as an open eye
// under a heavy brow. So as an eye closes beyond its rest opening, the lid is drawn over it: the
// area from the crease (three quarters of the way from the lid to the brow; from corner to corner
// under a half-ellipse, which keeps its height towards the corners) down to the moved upper lid becomes the
// portrait's own lid skin (filled from around it; near the lashes no darker than 0.8 of the lid's
// lit skin at rest, in the skin's hue, as a deep-set brow's shadow would make it, and as dark as
// the orbit at the crease), a little darker towards the lashes, with a band of lashes along the
// lid's edge (thickest in the middle, tapering to the corners); it fades in with the closure
// (nothing is drawn until a fifth of the opening is gone) and is feathered into the warped face.
// Each eye on its own, so a wink closes one eye.
//
// The eyeball does not move as a lid moves over it: the warp squeezes the iris and the white
// into a closing opening (an oval iris that dlib reads as an open eye under a heavy lid) and
// stretches them, lid shadow and all, into a widening one (an eye stretched, not a wider eye).
// So while an upper lid is away from its rest place, the opening between the moved lids shows
// the portrait's own eye at rest instead (carried by the eye corners' similarity, so a turned or
// tilted head carries it too), inset from the moved upper lid by a lash line's width so the lid
// edge the warp moved stays. Where a raised lid uncovers what the portrait never showed, each
// column goes on with the median of five samples of its clean part at rest (below the rest
// lid's lash shadow), so the white and the iris continue upwards.
//
// Thread-safety: immutable after create(); draw() touches only its output.

#include <array>

#include <opencv2/core.hpp>

#include "core/mpeg4/feature_points.hpp"
#include "core/synth/target.hpp"

namespace ftd::synth {

class EyeLids {
public:
    static EyeLids create(const TargetFace &target);

    // Draws the lids of the moved FPs (image coordinates of `frame`, the target's size) into
    // `frame`; only the eyes' bounding boxes are read or written. Returns the larger of the two
    // eyes' closures drawn, 0 (open as at rest, or wider) to 1 (shut). With `touched`, the boxes
    // written are added to it (its bounding rectangle).
    double draw(const mpeg4::FeaturePoints &moved, cv::Mat &frame, cv::Rect *touched = nullptr) const;

    // An eye's closure: 1 - opening / rest opening, clamped to 0..1 (0 = the face's left eye).
    double closure(const mpeg4::FeaturePoints &moved, int eye) const;

    const cv::Vec3f &lidColour(int eye) const { return lid_[static_cast<std::size_t>(eye)]; }
    const cv::Vec3f &lashColour(int eye) const { return lash_[static_cast<std::size_t>(eye)]; }
    // The lid's lit colour at rest (lidColour's luminance) in the hue of the skin between the
    // eyes and the mouth: what a shut lid in shadow is lifted towards.
    const cv::Vec3f &litLidColour(int eye) const { return litLid_[static_cast<std::size_t>(eye)]; }

private:
    // The eye at rest shown through the opening between the moved lids (see above); nothing
    // while the upper lid is where it was at rest. Adds the box written to `touched`.
    void drawEyeball(int eye, const mpeg4::FeaturePoints &moved, cv::Mat &frame, cv::Rect *touched) const;

    cv::Mat rest_;               // the portrait (shares the target's pixels)
    mpeg4::FeaturePoints restFps_;
    std::array<cv::Vec3f, 2> lid_, lash_, litLid_;
    std::array<double, 2> restOpening_{};
    double eyeDistance_ = 1;
    Point down_;  // the face's downward unit vector
};

}  // namespace ftd::synth
