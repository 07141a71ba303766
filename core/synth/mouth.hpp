#pragma once
// The inside of an opened mouth on a target whose portrait has it closed.
//
// Warping a closed mouth open stretches the thin band where the lips meet across the opening,
// which reads as lip texture pulled over nothing (FINDINGS.md, pitfall 10). The cavity is drawn
// instead: the area between the inner-lip curves (through the mouth corners 8.3, 8.4 and the
// inner-lip mid-points 2.2, 2.3) beyond the portrait's own opening, shaded from the target's own
// lip colour, darker towards its middle, feathered at its edge, fading in over the first few
// pixels of opening so a barely parted mouth only darkens. The upper teeth show as a band under
// the upper lip (a third of the opening, at most a tenth of the eye distance), off-white scaled to
// the face's own brightness and darker towards the mouth corners: a black hole where a smile
// shows teeth read as cartoonish on a photograph.
//
// Live driving has better than a drawn interior: the performer's own open mouth in the current
// frame (their teeth, tongue, an asymmetric or tongue-out shape). Given it, the cavity shows that
// instead: the performer's mouth, from corner to corner and inner lip to inner lip, mapped onto
// the target's moved mouth in the mouth's own coordinates (the share of the way from corner to
// corner, and from the upper inner-lip curve to the lower one there), so a smile whose corners
// rise to the upper lip maps as well as an open jaw; its brightness scaled by the target's skin
// luminance over the performer's, its colour by the portrait's light as its drawn teeth take it
// (the skin's hue at 60% of its saturation), not by the performer's skin (the camera balances its
// white, so that is their albedo: the skins' ratio per channel turned a ruddy performer's white
// teeth mint-green on a pale portrait), inside the same feathered inner-lip outline. A performer
// whose mouth is barely open gives no interior to copy: the drawn one is used.
//
// Thread-safety: immutable after create(); draw() touches only its output.

#include <opencv2/core.hpp>

#include "core/mpeg4/feature_points.hpp"
#include "core/synth/target.hpp"

namespace ftd::synth {

class MouthCavity {
public:
    static MouthCavity create(const TargetFace &target);

    // Draws the cavity of the moved FPs (image coordinates of `frame`, the target's size) into
    // `frame`; only the mouth's bounding box is read or written. Returns the opening beyond the
    // neutral, in px (0: nothing drawn). With `touched`, the box written is added to it (its
    // bounding rectangle).
    double draw(const mpeg4::FeaturePoints &moved, cv::Mat &frame, cv::Rect *touched = nullptr) const;
    // The same, filled from the performer's current frame (8-bit BGR, its own FPs) when their
    // mouth is open; both are borrowed for the call.
    double draw(const mpeg4::FeaturePoints &moved, cv::Mat &frame, const cv::Mat &performer,
                const mpeg4::FeaturePoints &performerFps, cv::Rect *touched = nullptr) const;

    const cv::Vec3f &lipColour() const { return lip_; }
    const cv::Vec3f &teethColour() const { return teeth_; }

private:
    double draw(const mpeg4::FeaturePoints &moved, cv::Mat &frame, const cv::Mat *performer,
                const mpeg4::FeaturePoints *performerFps, cv::Rect *touched) const;
    cv::Vec3f lip_, teeth_, skin_;
    cv::Vec3f tint_;  // the portrait's light: a white object's colour over its luminance
    double neutralOpening_ = 0;
    double eyeDistance_ = 1;
    Point down_;  // the face's downward unit vector (perpendicular to the eye line)
};

}  // namespace ftd::synth
