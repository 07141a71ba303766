#pragma once
// The per-frame geometry of a target face: its control points moved by FAPs (synthesis step 4)
// and the warp from a source in a fixed geometry into the target's region at those points.
//
// The warp is the project's PiecewiseAffineWarp, split in two so that a frame costs little: the
// triangles none of whose vertices any FAP moves (forehead, upper cheeks, anchors, eye corners,
// nose base) keep the maps built at enrolment, and only the triangles of the moving FPs are
// rasterised per frame and written over them. The moving triangles' union is bounded by points
// that never move, so it covers the same pixels every frame (folds included); a pixel they
// fail to cover keeps its neutral mapping.
//
// When the head turns (movedControl with a HeadPose: head_turn.hpp) every face point moves, and
// the whole warp is rebuilt for that frame instead; it is still one warp of the image per frame.
//
// The lids: the model's mesh has one point per lid (the FP at its middle) between the eye's
// corners, so a lid FAP moved a lid as a tent, its middle alone, and the lid's sides, where dlib
// and a viewer read the eye's opening, about half as far (their barycentric weights on the lid
// FP were 0.43-0.53 on a portrait). Each lid therefore gets two more points inside the warp:
// the portrait's own lid landmarks (iBUG 43 and 44 for FP 3.1, and so on: TargetFace::lids), or,
// for a target given by its FPs, a third of the way in from each corner at the lid FP's height
// over the corners' line. The FP is the mean of those two (fromIbug68), so they move with all
// of its movement, and otherwise as the mesh would carry them; the whole lid contour then moves
// with its FAP, corners fixed. They are placed by splitting the triangle they lie in at their
// own barycentric position, in the target and in every source alike, so the warp at rest is
// exactly the unsplit mesh's; a point within a barycentric weight of 0.05 of an edge (a lower
// lid's triangles hug the lid) goes onto that edge instead, splitting the two triangles that
// share it. A point near a vertex is not placed. A placed point whose triangles would fold
// stays where the mesh carries it. Until 2026-12-15 only the upper lids had such points, a
// quarter in from each corner with 0.75 of the FP's movement: an upper lid raised by 0.39 IRISD
// (FAP 19 = -400) moved the lid's edge at dlib's points by 0.70-0.87 of the command (s42, s1,
// the Mona Lisa, measured on the pixels), and a lower lid moved as a tent.
//
// The jaw: between the chin (2.1) and each jaw-side cheek point the model's mesh has one straight
// edge, and below it the triangles reach the far anchors. An opened jaw then moved the jaw line
// by the straight edge's share, less where it bulges out below the edge towards the anchors, and
// the chin came to a V (d18's yawns on s42, s4 and the Mona Lisa). So the jaw line gets points of
// its own, placed as the lid points are: the portrait's iBUG 4-12 but the chin (those below the
// jaw-side points and between them), or, for a target given by its FPs, two a side on the rounded
// jaw of compositeAlpha. Each is carried by the similarity that takes its jaw-side point and the
// chin at rest to where they are, so the jaw line keeps its shape along the edge and turns and
// scales with the face, and comes down further by a(1 - a) times the edge's opening beyond the
// face's similarity, a its place along the edge (0 at the side, 1 at the chin): a jaw line
// through the straight edge's middle comes down by 7/8 of the chin's drop where the edge brings
// 3/4 (the sides taking half the chin's). A jaw point whose triangles would fold gives up its own
// movement by halves until none does.
//
// Thread-safety: not thread-safe (setDestination() changes the per-frame warp); use one per thread.

#include <array>
#include <optional>
#include <vector>

#include <opencv2/core.hpp>

#include "core/geometry/piecewise_affine.hpp"
#include "core/mpeg4/faps.hpp"
#include "core/synth/head_turn.hpp"
#include "core/synth/target.hpp"

namespace ftd::synth {

// Sampling maps of one source whose control points never change, at the target's neutral
// geometry (built once; see TargetWarp::cache).
struct CachedMaps {
    std::vector<Point> source;  // the source's control points, then its lid points

    cv::Mat x, y;  // CV_32FC1, region size
};

class TargetWarp {
public:
    // `triangles` index the control points (the model's fixed triangulation); `border` is kept
    // free of moved points (the composite's feather must fit inside the region).
    TargetWarp(const TargetFace &target, std::vector<geometry::Triangle> triangles, double border);

    // The target's control points (image coordinates) after the FAPs: its 32 FPs moved by
    // applyFaps in its own FAPUs, the head-rigid points where they are, except what the FAPs
    // carry along: a pupil keeps its place between the lids of a closing eye (so the lid cannot
    // fold over it); a corner drawn in towards the lips' middle by more than about a third of its
    // distance from it is eased towards two thirds at most; the lips' sides (8.5-8.8) take their
    // corner's sideways movement in proportion to how far out towards it they sit (a pucker does
    // not fold the lip at its corner); a lower lip whose middle (8.2) drops past talking's range
    // hangs round from its corners, its sides (8.7, 8.8) within a circle's sag of the middle (not
    // a V); the chin (2.1, 2.10) comes down with a lower lip that drops by more than a fifth of
    // their rest distance below it, keeping four fifths of it (one jaw: the skin between lip and
    // chin is not squeezed); and the jaw-side cheek points take half of the chin's movement (the
    // lower face turns down; the chin does not drop alone into a V). A moved FP that would leave
    // the region less its border is held at that edge.
    std::vector<Point> movedControl(const mpeg4::FapVector &faps) const;
    // The same, and then the face (every control point but the far anchors) turned by `head` in
    // 3D and projected back (HeadTurn, head_turn.hpp), so the head tilts, shakes and nods while
    // background and shoulders stay. The caller bounds the angles. Ensures no triangle folds: if
    // the turn would flip a triangle of the mesh (against the FAPs' points unturned; triangles
    // already slivers left out), yaw and pitch are scaled down together until none does (the
    // roll, a rigid turn, is kept); turnScale() says by how much.
    std::vector<Point> movedControl(const mpeg4::FapVector &faps, const HeadPose &head) const;
    // The share of the asked yaw and pitch the last movedControl(faps, head) applied (1: all).
    double turnScale() const { return turnScale_; }
    const HeadTurn &headTurn() const { return turn_; }

    // Sets the destination of the per-frame warp (image coordinates, kControlCount points).
    void setDestination(const std::vector<Point> &control);

    // Maps for a source whose points never change, from the cache (fast), or for any source.
    // Outputs are CV_32FC1 of the region's size, in source image coordinates.
    CachedMaps cache(std::vector<Point> source) const;
    void maps(const CachedMaps &cached, cv::Mat &mapX, cv::Mat &mapY) const;
    void maps(const std::vector<Point> &source, cv::Mat &mapX, cv::Mat &mapY) const;

    const cv::Rect &region() const { return region_; }
    // The mesh the warp uses: the model's triangles with the lid points' splits; indices past
    // kControlCount are the lid points.
    const std::vector<geometry::Triangle> &triangles() const { return base_.triangles(); }
    // The mesh's points at rest, region coordinates: the control points, then the lid points.
    const std::vector<Point> &restPoints() const { return neutral_; }
    // The same points where the last setDestination() put them (region coordinates).
    const std::vector<Point> &destinationPoints() const { return dst_; }
    // The triangles with a vertex some FAP moves (indices into triangles()).
    const std::vector<int> &movingTriangles() const { return moving_; }

private:
    // A point the warp adds to the model's mesh (see the header comment): where it splits the
    // mesh, and what moves it: a lid, or the jaw.
    struct MeshPoint {
        geometry::Triangle triangle;   // the triangle it split (indices of the extended points)
        std::array<double, 3> bary{};  // its barycentric position there, at the neutral
        bool jaw = false;
        // A lid point:
        std::size_t lid = 0;                   // product index of its lid's FP (3.1 .. 3.4)
        std::size_t cornerA = 0, cornerB = 0;  // product indices of its eye's corners
        std::array<std::size_t, 3> eye{};      // its eye's lid FPs and pupil (upper, lower, pupil)
        // A jaw point: its jaw-side cheek point (a control index), and how far along the edge
        // from there to the chin it lies (0..1, its projection).
        std::size_t side = 0;
        double alpha = 0;
    };
    // kControlCount points extended with the mesh points: carried by the mesh (and, with
    // `own`, by their lid's or the jaw's own movement). `control` may be in any frame (image or
    // region coordinates): a lid's own movement is measured against its eye corners there, the
    // jaw's against the chin, its jaw-side point and the eyes' outer corners.
    std::vector<Point> extended(const std::vector<Point> &control, bool own) const;
    // Adds a mesh point at p (region coordinates) to the mesh `refined`: splits the triangle it
    // lies in, or, near an edge, that edge; not placed where either would make a sliver.
    void placePoint(Point p, MeshPoint l, std::vector<geometry::Triangle> &refined);
    // The jaw points: on the portrait's jaw line (or a rounded one) between the chin and the
    // jaw-side cheek points.
    void placeJawPoints(const TargetFace &target, std::vector<geometry::Triangle> &refined);

    cv::Rect region_;
    cv::Rect inner_;                      // region less the border, region coordinates
    mpeg4::FeaturePoints fps_;
    mpeg4::Fapus fapus_;
    double eyeDistance_ = 1;  // the target's, px
    std::vector<MeshPoint> points_;
    std::vector<Point> neutral_;          // control points and mesh points, region coordinates
    geometry::PiecewiseAffineWarp base_;  // all triangles at the neutral geometry
    std::vector<int> moving_;
    std::vector<geometry::Triangle> movingTris_;
    // The per-frame warp over the moving triangles, rebuilt when they move.
    geometry::PiecewiseAffineWarp frame_;
    std::vector<Point> dst_;              // the last destination, extended
    bool moved_ = false;
    // When a point no FAP moves has moved too (the head turned), the whole warp per frame.
    std::vector<bool> movingPoint_;
    std::optional<geometry::PiecewiseAffineWarp> full_;
    bool fullWarp_ = false;
    HeadTurn turn_;
    mutable double turnScale_ = 1;
};

// Alpha compositing of a warped BGRA image into the frame's region:
// frame = frame + a (warped - frame), with `base` (the target image's region) as the untouched
// value, a = warped alpha / 255. All 8-bit, same size. Pixels with a = 0 get `base`.
void compositeRegion(const cv::Mat &warpedBgra, const cv::Mat &base, cv::Mat &out);

}  // namespace ftd::synth
