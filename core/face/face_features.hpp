#pragma once
// What a viewer reads off a face, measured from its 68 iBUG landmarks: how open each eye is, how
// high the brows sit, how open and wide the mouth is, whether its corners rise, how far the jaw
// has dropped, and the head's roll. The follow report compares these between a performer and the
// avatar driven by them (does the avatar do what the visitor does?), so they are defined the same
// way on any face, independent of the project's FAPs and FAPUs: that is what keeps the meter
// honest about the synthesis.
//
// Every length is in inter-ocular distances (between the two eye centres, the means of each eye's
// six points), measured in the face's own frame: x along the line through the outer eye corners
// (36 -> 45), y perpendicular to it, pointing down the face. So a tilted head reads the same as an
// upright one, and a face twice as large gives the same numbers.
//
// Pure functions on plain data; thread-safe.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/mpeg4/feature_points.hpp"
#include "core/mpeg4/ibug68.hpp"

namespace ftd::face {

enum class Feature {
    EyeLeft,      // the face's left eye: upper to lower lid (iBUG 43,44 to 47,46)
    EyeRight,     // the face's right eye (37,38 to 41,40)
    EyeBoth,      // their mean
    BrowInner,    // the inner brow ends (21, 22) above the eye-corner line, mean of both
    BrowOuter,    // the outer brow ends (17, 26) above the eye-corner line, mean of both
    BrowLeft,     // the face's left brow (22..26) above the eye-corner line
    BrowRight,    // the face's right brow (17..21)
    MouthOpen,    // inner lips apart (61,62,63 to 67,66,65)
    MouthWidth,   // outer mouth corners apart (48 to 54)
    MouthCorners, // the mouth corners (48, 54) above the eye-corner line (negative; rises in a smile)
    JawDrop,      // the chin (8) below the eye-corner line
    HeadRoll,     // the eye-corner line's angle to the image x axis, degrees (not a length)
};
constexpr std::size_t kFeatureCount = 12;
using FeatureVector = std::array<double, kFeatureCount>;

// Stable identifiers (follow.json keys, plot legends): "eye_left", ..., "head_roll".
const char *featureName(Feature f);
const char *featureName(std::size_t index);

// The features of one face. Requires landmarks of a face (not all in one point); returns nullopt
// when the eye distance is degenerate (under 1 px).
std::optional<FeatureVector> measureFeatures(const mpeg4::IbugLandmarks &landmarks);

// The same features read off a face's 32 MPEG-4 FPs (mpeg4::fromIbug68's points): what a
// synthesiser asked of its avatar's geometry. Exactly measureFeatures of landmarks whose FPs
// these are for the eyes, the inner and outer brows, the mouth's width and corners, the jaw and
// the roll; the side brows from 3 of their 5 points, the mouth opening from the inner lips'
// middles alone.
std::optional<FeatureVector> featuresOfFps(const mpeg4::FeaturePoints &fps);

// How faithfully one series follows another, per feature, over the frames where both have a face.
struct FollowStat {
    int frames = 0;            // pairs used
    double sdPerformer = 0;    // standard deviation of the performer's feature
    double sdAvatar = 0;
    double r = 0;              // Pearson correlation (0 when either side does not vary)
    double gain = 0;           // least-squares slope of avatar on performer (0 when it does not vary)
    bool moved = false;        // sdPerformer >= the threshold the stats were computed with
};

// Requires performer.size() == avatar.size(); a nullopt on either side leaves that frame out.
// `movedThreshold` is in inter-ocular distances; the roll counts as moved from 1 degree of s.d.
std::array<FollowStat, kFeatureCount> followStats(const std::vector<std::optional<FeatureVector>> &performer,
                                                  const std::vector<std::optional<FeatureVector>> &avatar,
                                                  double movedThreshold = 0.01);

}  // namespace ftd::face
