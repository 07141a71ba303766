#pragma once
// Triangulation-based piecewise-affine warping: the one warp the method uses, both to bring
// training frames into the neutral geometry and to move a target face to its new FPs.
//
// A warp is defined by its destination: control points, a fixed triangulation over them, and
// the output size. Each output pixel inside a triangle is mapped to the source image by the same
// barycentric weights on the source control points, so that a triangle's vertices land exactly
// on theirs. The barycentric table depends only on the destination, so a warp into a fixed
// geometry (the model crop) is built once and then costs one remap per frame.
//
// Thread-safety: a built PiecewiseAffineWarp is immutable (but for rebuild()); apply() and maps()
// may run concurrently.

#include <array>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "core/common/point.hpp"
#include "core/common/result.hpp"

namespace ftd::geometry {

using Triangle = std::array<int, 3>;

// Delaunay triangles over `points` (indices into it), counter-clockwise in image coordinates.
// Requires at least three points not all on a line; Degenerate otherwise.
Result<std::vector<Triangle>> delaunay(const std::vector<Point> &points);

// Twice the signed area (positive when counter-clockwise in the y-down image frame, i.e.
// clockwise on screen; only the sign's agreement between two shapes matters).
double signedArea2(const Point &a, const Point &b, const Point &c);

// The triangles whose orientation in `moved` differs from `reference`, or whose area collapses
// below `minAreaFraction` of the reference area: folds that a warp would smear.
std::vector<int> flippedTriangles(const std::vector<Triangle> &triangles,
                                  const std::vector<Point> &reference,
                                  const std::vector<Point> &moved, double minAreaFraction = 0.02);

// The point `p` of the mesh at `from` carried to the same mesh at `to` (same count and order) by
// the affine map of the first triangle that holds it; nullopt when none does (or every one that
// would is degenerate at `from`).
std::optional<Point> carryThroughMesh(Point p, const std::vector<Point> &from, const std::vector<Point> &to,
                                      const std::vector<Triangle> &triangles);

class PiecewiseAffineWarp {
public:
    // Requires valid triangle indices into dstPoints; pixels of `size` outside every triangle
    // are left out (mask 0). Triangles are rasterised in order: a pixel covered twice (folded
    // triangles) takes the later one. Rows are rasterised as spans, so building costs in
    // proportion to the area the triangles cover, not to `size`.
    PiecewiseAffineWarp(std::vector<Point> dstPoints, std::vector<Triangle> triangles,
                        cv::Size size);

    // Rasterises again for moved destination points (same count, triangles and size), reusing
    // the buffers: a warp whose destination changes every frame is rebuilt, not re-created.
    // Not to be called while another thread uses this warp.
    void rebuild(const std::vector<Point> &dstPoints);

    // The source image resampled into the destination geometry: `srcPoints` are the control
    // points' positions in `src` (same count and order as dstPoints). Bilinear; source pixels
    // beyond the image repeat its edge, so anchors may lie outside it. Pixels outside every
    // triangle get `outside`.
    cv::Mat apply(const cv::Mat &src, const std::vector<Point> &srcPoints,
                  const cv::Scalar &outside = cv::Scalar::all(0)) const;

    // The sampling maps of apply() (CV_32FC1 x and y), for callers that remap several images.
    void maps(const std::vector<Point> &srcPoints, cv::Mat &mapX, cv::Mat &mapY) const;

    // The same values written for the covered pixels only; the others keep what mapX and mapY
    // hold. Requires both CV_32FC1 of size() (views into larger maps are fine). This composes a
    // warp from parts: maps of the triangles that stay put, computed once, overwritten every
    // frame by a warp over the few triangles that move (rasterised every frame).
    void mapsInto(const std::vector<Point> &srcPoints, cv::Mat &mapX, cv::Mat &mapY) const;

    const cv::Mat &coverage() const { return coverage_; }  // CV_8UC1, 255 inside a triangle
    cv::Size size() const { return size_; }
    const std::vector<Point> &dstPoints() const { return dst_; }
    const std::vector<Triangle> &triangles() const { return tris_; }

private:
    std::vector<Point> dst_;
    std::vector<Triangle> tris_;
    cv::Size size_;
    // Per triangle: its barycentric weights as affine functions of the destination pixel,
    // relative to its first vertex (for precision far from the origin):
    // wb = bx dx + by dy, wc = cx dx + cy dy, wa = 1 - wb - wc, with (dx, dy) = p - a.
    struct Barycentric {
        double ax, ay, bx, by, cx, cy;
        bool ok;  // not degenerate
        Barycentric(const Point &a, const Point &b, const Point &c);
    };
    // A run of pixels x0..x1 of row y inside one triangle. Runs are in triangle order, so a
    // pixel two triangles cover (a fold, or a shared edge) is written last by the later one.
    struct Span {
        int y, x0, x1, triangle;
    };
    std::vector<Barycentric> bary_;
    std::vector<Span> spans_;
    cv::Mat coverage_;

    void rasterise();
};

}  // namespace ftd::geometry
