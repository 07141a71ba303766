#pragma once
// Target enrolment: a neutral portrait B made ready to be driven (the once-only part of
// synthesis). The face is found with dlib (or its 32 FPs are given), its FAPUs measured, and its
// head-rigid control points and the region synthesis may change are fixed.
//
// The region is the face hull (FPs, forehead, cheeks) grown by what expressions can move (brows
// up, the jaw down) and by the composite's feather; everything outside it is never read or
// written per frame, so hair, background and neck stay as they are.
//
// All values here are plain data; thread-safe to read. enrolTarget with a landmarker is not
// thread-safe (the landmarker is not).

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/result.hpp"
#include "core/face/face_landmarker.hpp"
#include "core/mpeg4/fapu.hpp"
#include "core/mpeg4/feature_points.hpp"

namespace ftd::synth {

struct TargetFace {
    cv::Mat image;                // the portrait, CV_8UC3, owned (a deep copy of the input)
    mpeg4::FeaturePoints fps;     // its 32 FPs, image coordinates
    mpeg4::Fapus fapus;           // measured on fps
    std::vector<Point> control;   // texture::neutralControlPoints(fps): kControlCount points
    cv::Rect faceBox;             // the detector's box (the FPs' bounding box when FPs were given)
    cv::Rect region;              // the part of the image synthesis may change, inside the image
    double eyeDistance = 0;       // px between the pupils (3.5, 3.6)
    double detectScale = 0;       // the detector scale that found it (0 when FPs were given)
    int facesFound = 1;           // faces the detector found (the enrolled one among them)
    // > 1: the portrait was enlarged by this much before enrolment (EnrolOptions::enlargeSmallFaces);
    // image, FPs and every length here are the enlarged image's, and so is the avatar's size.
    double enlarged = 1.0;
    // Non-empty when FPs lie beyond the image's edge (EnrolOptions::maxOutside): how far and
    // which, for a tool's warning.
    std::string runsOff;
    std::string otherFaces;       // when several: "N faces found: 0: WxH at (x,y); 1: ..." (else empty)
    // dlib's jaw line (iBUG points 0-16, ear to ear through the chin), image coordinates: the
    // composite follows the portrait's own chin with it. Empty when the FPs were given.
    std::vector<Point> jaw;
    // dlib's lid points, image coordinates: the face's left eye's upper lid (iBUG 43, 44) and
    // lower lid (46, 47), then the right eye's (37, 38; 40, 41). The warp moves the lids there
    // (target_warp.hpp). Empty when the FPs were given.
    std::vector<Point> lids;
    // All 68 of dlib's landmarks, image coordinates: the head turn fits the portrait's own 3D
    // pose to them (head_turn.hpp). nullopt when the FPs were given.
    std::optional<mpeg4::IbugLandmarks> landmarks;
};

struct EnrolOptions {
    // Scales at which the HOG detector is tried, in turn, until one finds a face (see
    // face::DetectOptions). The default tries the image as is, then half size (large or painted
    // faces: the Mona Lisa is found at 0.5), then double size (small faces).
    std::vector<double> detectScales{1.0, 0.5, 2.0};
    std::optional<int> face;      // which face (numbered from 0, largest first); default: the largest
    // Below this many pixels between the pupils the face is refused: IRISD would be under about
    // 4 px, so eyelid FAPs move the lids by whole pixels, and dlib's fit itself is unreliable.
    double minEyeDistance = 40.0;
    // With the landmarker: a face the detector finds but under minEyeDistance is not refused; the
    // portrait is enlarged (bicubic, to even sides) so that it has enlargeTo times minEyeDistance
    // between the pupils, and dlib fitted again on the enlarged image. A thumbnail (a 180 px portrait has
    // about 36 px) is then driven at the enlarged size rather than turned away. Faces that would
    // need more than maxEnlarge are refused as too small. Given FPs are never enlarged.
    bool enlargeSmallFaces = true;
    double enlargeTo = 1.25;
    double maxEnlarge = 4.0;
    // FPs may lie this many eye distances beyond the image's edge (a portrait cropped tight at
    // the chin or a cheek); further out the face is refused. Half an eye distance leaves the
    // lips inside when the chin is cut off.
    double maxOutside = 0.5;
};

// Enrols a face whose FPs are known. Fails with InvalidArgument when the image is empty or not
// 8-bit grey/BGR, when the face is too small, or when its FPs lie further beyond the image's edge
// than options.maxOutside (nearer, `runsOff` says so); Degenerate when
// its FAPUs cannot be measured (a closed eye, a mirrored face).
Result<TargetFace> enrolTarget(const cv::Mat &image, const mpeg4::FeaturePoints &fps,
                               const EnrolOptions &options = {});

// Finds the face with dlib, then enrols it: options.face, or the largest when several are found
// (facesFound and otherFaces say so, for a tool to warn); a small face enlarged first (see
// EnrolOptions::enlargeSmallFaces; `enlarged` says so). Fails with NotFound when no scale
// finds a face, and with InvalidArgument when options.face picks one that is not there.
Result<TargetFace> enrolTarget(const cv::Mat &image, face::FaceLandmarker &landmarker,
                               const EnrolOptions &options = {});

// "its face has only N px between the pupils: the portrait was enlarged K x to WxH (the
// avatar's size)" for a tool's warning; requires t.enlarged > 1.
std::string describeEnlarged(const TargetFace &t);

}  // namespace ftd::synth
