#pragma once
// A 3D face posed and projected as head_pose_3d.hpp's scaled orthographic camera sees it: exact
// landmarks of a turned, nodded or tilted head, for tests of the pose models.

#include <cmath>

#include "core/mpeg4/head_pose_3d.hpp"

namespace ftd::test {

struct Rot {
    double m[3][3];
};

// Rz(roll) Ry(yaw) Rx(pitch), radians, as HeadPose3d documents.
inline Rot rotation(double yaw, double pitch, double roll) {
    const double cy = std::cos(yaw), sy = std::sin(yaw), cp = std::cos(pitch), sp = std::sin(pitch),
                 cr = std::cos(roll), sr = std::sin(roll);
    const double Rx[3][3] = {{1, 0, 0}, {0, cp, -sp}, {0, sp, cp}};
    const double Ry[3][3] = {{cy, 0, sy}, {0, 1, 0}, {-sy, 0, cy}};
    const double Rz[3][3] = {{cr, -sr, 0}, {sr, cr, 0}, {0, 0, 1}};
    double a[3][3] = {}, r[3][3] = {};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) a[i][j] += Ry[i][k] * Rx[k][j];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) r[i][j] += Rz[i][k] * a[k][j];
    Rot out{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) out.m[i][j] = r[i][j];
    return out;
}

// image point = scale * first two rows of (r X) + t.
inline mpeg4::IbugLandmarks project(const mpeg4::MeanFace3d &f, const Rot &r, double scale, Point t) {
    mpeg4::IbugLandmarks out{};
    for (std::size_t i = 0; i < mpeg4::kIbugCount; ++i) {
        const mpeg4::Point3 &p = f[i];
        out[i] = {scale * (r.m[0][0] * p.x + r.m[0][1] * p.y + r.m[0][2] * p.z) + t.x,
                  scale * (r.m[1][0] * p.x + r.m[1][1] * p.y + r.m[1][2] * p.z) + t.y};
    }
    return out;
}

// A pinhole camera `focal` pixels from the image, the face's origin `distance` (the face's units)
// in front of it on its axis, which meets the image at `centre`: a close webcam (`project` is a
// far camera).
inline mpeg4::IbugLandmarks projectPinhole(const mpeg4::MeanFace3d &f, const Rot &r, double focal,
                                           double distance, Point centre) {
    mpeg4::IbugLandmarks out{};
    for (std::size_t i = 0; i < mpeg4::kIbugCount; ++i) {
        const mpeg4::Point3 &p = f[i];
        const double x = r.m[0][0] * p.x + r.m[0][1] * p.y + r.m[0][2] * p.z;
        const double y = r.m[1][0] * p.x + r.m[1][1] * p.y + r.m[1][2] * p.z;
        const double z = r.m[2][0] * p.x + r.m[2][1] * p.y + r.m[2][2] * p.z;
        out[i] = {centre.x + focal * x / (distance + z), centre.y + focal * y / (distance + z)};
    }
    return out;
}

}  // namespace ftd::test
