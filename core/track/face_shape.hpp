#pragma once
// Geometry on fitted 68-point (iBUG) shapes that the live tracker uses to judge a fit: how far a
// shape is from a face at all (the predictor always returns a shape, even on a hand), how much
// it changed non-rigidly since the previous frame, and an identity signature telling one
// visitor from another. All functions are pure and thread-safe.

#include <array>
#include <cstddef>

#include "core/mpeg4/head_pose.hpp"
#include "core/mpeg4/ibug68.hpp"

namespace ftd::track {

using mpeg4::IbugLandmarks;

// The least-squares similarity (scale, rotation, translation; no reflection) mapping the
// landmarks `from[i]` onto `to[i]` for the i in `indices` (count entries). Requires count >= 2
// and points that do not all coincide; otherwise the identity is returned.
mpeg4::Similarity alignShapes(const IbugLandmarks &from, const IbugLandmarks &to,
                              const int *indices, std::size_t count);
mpeg4::Similarity alignShapes(const IbugLandmarks &from, const IbugLandmarks &to);  // all 68

// Distance between the outer eye corners (landmarks 36 and 45), the shape's size unit here.
double eyeCornerDistance(const IbugLandmarks &shape);

// How far `shape` is from `mean` (the predictor's mean shape): the RMS landmark distance after
// the best similarity from shape to mean, in units of the mean's eye-corner distance. Measured
// on dlib fits of real faces: 0.045 to 0.155 (frontal to turned, smiling, yawning).
double shapeResidual(const IbugLandmarks &shape, const IbugLandmarks &mean);

// The non-rigid change from `previous` to `current` (two fits of one face in successive
// frames): RMS landmark distance after the best similarity, in units of the previous
// eye-corner distance. Rigid motion (the head moving, turning in plane, scaling) is excluded.
double nonRigidChange(const IbugLandmarks &previous, const IbugLandmarks &current);

// Rigid jump between two fits: displacement of the shape's centroid in units of the previous
// eye-corner distance, and the absolute log of the scale ratio.
struct RigidJump {
    double translation = 0.0;
    double logScale = 0.0;
};
RigidJump rigidJump(const IbugLandmarks &previous, const IbugLandmarks &current);

// Where the nose tip (30) sits between the outer eye corners (36, 45) once the eye line is
// level: 0 centred, about +-1 at a corner; positive when the nose tip is on the image's right.
// A proxy for yaw (roughly 0.6 sin(yaw) on dlib fits) that needs no 3D model.
double yawProxy(const IbugLandmarks &shape);

// The landmarks that describe a face's build and hardly move with expression: eye corners,
// nose bridge, nostrils and the upper jaw line.
constexpr std::array<int, 19> kIdentityLandmarks = {0,  1,  2,  14, 15, 16, 27, 28, 29, 30,
                                                    31, 32, 33, 34, 35, 36, 39, 42, 45};

// The identity landmarks of `shape` mapped onto the mean shape by the similarity that best
// aligns them, in units of the mean's eye-corner distance: comparable between visitors whatever
// their position and size in the image.
struct IdentitySignature {
    std::array<Point, kIdentityLandmarks.size()> points{};
};
IdentitySignature identitySignature(const IbugLandmarks &shape, const IbugLandmarks &mean);

// A signature depends on the head's yaw as much as on the person (the 2D projection of the
// face changes), so visitors are compared at matching yaw: measured on the clips with probes of
// 10 frames against each clip's others at the nearest yaw, the same person gave a median 0.02 to
// 0.035 (95th percentile 0.055 to 0.075), two people 0.056 to 0.145 (5th percentile 0.032 and up).
// RMS distance between two signatures (same unit as the signatures).
double identityDistance(const IdentitySignature &a, const IdentitySignature &b);

// The per-coordinate median of signatures (requires at least one).
IdentitySignature medianSignature(const IdentitySignature *signatures, std::size_t count);

}  // namespace ftd::track
