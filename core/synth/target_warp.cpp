#include "core/synth/target_warp.hpp"

#include <algorithm>
#include <cmath>

#include "core/ftd/face_geometry.hpp"

namespace ftd::synth {

namespace {

// Per control point: whether some FAP moves it (directly, or as it carries it along below).
std::vector<bool> movingPoints() {
    std::vector<bool> m(texture::kControlCount, false);
    for (const auto &g : mpeg4::kProductFapGeometry) m[g.fpIndex] = true;
    m[*mpeg4::productIndex({3, 5})] = m[*mpeg4::productIndex({3, 6})] = true;  // they follow the lids
    m[mpeg4::kFpCount + texture::kForeheadCount + 2] = m[mpeg4::kFpCount + texture::kForeheadCount + 5] = true;  // the jaw
    return m;
}

// The control points FAPs carry along without being their FP. The pupils (3.5, 3.6) sit between
// the lids in the mesh: left where they are, a closing upper lid would cross them and fold its
// triangles, which reads as an eye opening (a blink measured as the opposite, r -0.5 on d14). So
// while an eye is less open than at rest, its pupil keeps its fraction of the way from the upper
// to the lower lid and the eye closes by compressing. The jaw-side cheek points follow half of the
// chin's movement, so the lower face turns down about the ear instead of the chin alone dropping
// into a V.
constexpr double kJawSideShare = 0.5;
// The jaw-side cheek points (control indices: face_geometry.hpp's cheek points, per side the
// third).
constexpr std::size_t kJawSides[2] = {mpeg4::kFpCount + texture::kForeheadCount + 2,
                                      mpeg4::kFpCount + texture::kForeheadCount + 5};
// The chin and the lower lip sit on one bone: as the jaw opens they go down together, and the
// lower lip's own drop on the jaw is a small part of the distance between them. dlib's chin
// lags the lip on wide openings (0.75-0.85 of its drop on d18's yawns), and with the FAPs as
// measured the portrait's chin came 0.4-0.6 of the way, the skin between lip and chin squeezed
// to half its height and the lip pressed into a V over it. So the chin (2.1) and the point above
// it (2.10) go down at least as far as the lower lip's middle (8.2) less this share of their
// rest distance below it: the lip's own drop on the jaw. That distance is about half an eye
// distance, so the lip drops about 0.1 eye distances on its own; talking's lower lip drops
// 0.13-0.15 at its 99th percentile (d9, d13), which asks at most a few hundredths more of the
// chin than its FAPs did (less where the jaw opened too): only a wide opening moves the chin much
// further.
constexpr double kLipOnJawShare = 0.2;

void chinWithTheLowerLip(mpeg4::FeaturePoints &moved, const mpeg4::FeaturePoints &neutral) {
    const double drop = moved.at(8, 2).y - neutral.at(8, 2).y;
    for (const mpeg4::FeaturePointId id :
         {mpeg4::FeaturePointId{2, 1}, mpeg4::FeaturePointId{2, 10}}) {
        const double below = neutral.at(id).y - neutral.at(8, 2).y;
        if (!(below > 0)) continue;
        moved.at(id).y = std::max(moved.at(id).y, neutral.at(id).y + drop - kLipOnJawShare * below);
    }
}

// The lower lip hangs from its corners as a band, round at the bottom. On d18's yawns the
// performer's lip sides (8.7, 8.8) dropped 0.87 of its middle (8.2), but on a portrait whose mouth
// is wider than the performer's for its size they sit nearer the corners, and the lip came out a
// V with its point at 8.2 over a chevron of shading. So once the middle has dropped past talking's
// range (kRoundLipFrom to kRoundLipFull eye distances, eased in), each side hangs above the middle
// by no more than a circle's sag there, R - sqrt(R^2 - x^2) for a side at a horizontal distance x
// from the middle, R the half-width of the moved mouth, or than it did at rest if that was more.
// A smile, whose middle stays, keeps its own lower lip.
constexpr double kRoundLipFrom = 0.1, kRoundLipFull = 0.2;

void roundLowerLip(mpeg4::FeaturePoints &moved, const mpeg4::FeaturePoints &neutral,
                   double eyeDistance) {
    const double drop = moved.at(8, 2).y - neutral.at(8, 2).y;
    const double w = std::clamp(
        (drop / eyeDistance - kRoundLipFrom) / (kRoundLipFull - kRoundLipFrom), 0.0, 1.0);
    if (!(w > 0)) return;
    const double half = 0.5 * std::abs(moved.at(8, 3).x - moved.at(8, 4).x);
    for (const mpeg4::FeaturePointId id :
         {mpeg4::FeaturePointId{8, 7}, mpeg4::FeaturePointId{8, 8}}) {
        const double x = std::abs(moved.at(id).x - moved.at(8, 2).x);
        if (!(x < half)) continue;
        const double hang =
            std::max(half - std::sqrt(half * half - x * x), neutral.at(8, 2).y - neutral.at(id).y);
        const double highest = moved.at(8, 2).y - hang;
        if (moved.at(id).y < highest) moved.at(id).y += w * (highest - moved.at(id).y);
    }
}

// A pucker narrows the mouth to about half its width at most, but the mouth width's response gain
// (up to 1.5, measured on narrowings of 0.1 MW a side) took d18's (0.3 MW a side) to nearly the
// whole width: the corners all but met. Each corner's movement towards the lips' middle is soft-
// limited: as asked up to kCornerKnee of its rest distance from the middle, then eased towards
// kCornerMostIn of it (tanh), so the mouth keeps at least 35% of its rest width.
constexpr double kCornerKnee = 0.325, kCornerMostIn = 0.65;

// The lips' middle across the face at rest: halfway between the outer lips' middles (8.1, 8.2).
double lipsMiddleX(const mpeg4::FeaturePoints &neutral) {
    return 0.5 * (neutral.at(8, 1).x + neutral.at(8, 2).x);
}

void cornersNoFurtherIn(mpeg4::FeaturePoints &moved, const mpeg4::FeaturePoints &neutral) {
    const double mid = lipsMiddleX(neutral);
    for (const mpeg4::FeaturePointId id :
         {mpeg4::FeaturePointId{8, 3}, mpeg4::FeaturePointId{8, 4}}) {
        const double half = neutral.at(id).x - mid;  // signed: outwards
        if (!(std::abs(half) > 0)) continue;
        const double in = (neutral.at(id).x - moved.at(id).x) / half;  // share of `half` moved in
        const double knee = kCornerKnee, room = kCornerMostIn - kCornerKnee;
        if (!(in > knee)) continue;
        moved.at(id).x = neutral.at(id).x - half * (knee + room * std::tanh((in - knee) / room));
    }
}

// The lips are a band between their corners: MPEG-4 moves the corners sideways (8.3, 8.4) but has
// no sideways FAP for the lips' sides (8.5-8.8), so a pucker that drew the corners in past the
// sides folded the lip over itself at the corner, as a straight cut through the lip, and a
// smile stretched the lip at its corners alone. Each side takes its corner's sideways movement
// in proportion to how far out towards that corner it sits from the lips' middle (8.1, 8.2).
void lipSidesWithTheCorners(mpeg4::FeaturePoints &moved, const mpeg4::FeaturePoints &neutral) {
    const double mid = lipsMiddleX(neutral);
    struct Side {
        mpeg4::FeaturePointId corner, upper, lower;
    };
    for (const Side &s : {Side{{8, 3}, {8, 5}, {8, 7}}, Side{{8, 4}, {8, 6}, {8, 8}}}) {
        const double span = neutral.at(s.corner).x - mid;
        if (!(std::abs(span) > 0)) continue;
        const double dx = moved.at(s.corner).x - neutral.at(s.corner).x;
        for (const mpeg4::FeaturePointId id : {s.upper, s.lower}) {
            moved.at(id).x += std::clamp((neutral.at(id).x - mid) / span, 0.0, 1.0) * dx;
        }
    }
}

void followLids(std::vector<Point> &out, const mpeg4::FeaturePoints &neutral, mpeg4::FeaturePointId upper,
                mpeg4::FeaturePointId lower, mpeg4::FeaturePointId pupil) {
    const std::size_t iu = *mpeg4::productIndex(upper), il = *mpeg4::productIndex(lower), ic = *mpeg4::productIndex(pupil);
    const double u0 = neutral[iu].y, l0 = neutral[il].y, c0 = neutral[ic].y;
    const double u = out[iu].y, l = out[il].y;
    if (!(l0 - u0 > 0)) return;
    if (l - u < l0 - u0) {
        const double f = std::clamp((c0 - u0) / (l0 - u0), 0.0, 1.0);
        out[ic].y = u + f * std::max(0.0, l - u);
    } else {
        out[ic].y = std::clamp(c0, std::min(u, l), std::max(u, l));
    }
}

// The lid points move with all of their lid FP's movement: the FP is their mean (fromIbug68:
// 3.1 is the mean of iBUG 43 and 44), so a lid FAP's displacement is theirs.
constexpr double kLidSideShare = 1.0;
// A lid point whose smallest barycentric weight in the triangle it lies in is under this would
// make a sliver: it is put on the nearest edge instead, and that edge is split.
constexpr double kSliverWeight = 0.05;

// Barycentric weights of p in triangle (a, b, c); nullopt when the triangle is degenerate.
std::optional<std::array<double, 3>> barycentric(Point p, Point a, Point b, Point c) {
    using geometry::signedArea2;
    const double area = signedArea2(a, b, c);
    if (std::abs(area) < 1e-9) return std::nullopt;
    return std::array<double, 3>{signedArea2(p, b, c) / area, signedArea2(a, p, c) / area, signedArea2(a, b, p) / area};
}

// The similarity taking (a0, b0) to (a1, b1), applied to p (complex: a1 + (p - a0) (b1 - a1) / (b0 - a0)).
Point alongCorners(Point p, Point a0, Point b0, Point a1, Point b1) {
    const Point d0 = b0 - a0, d1 = b1 - a1, q = p - a0;
    const double n = d0.x * d0.x + d0.y * d0.y;
    if (!(n > 0)) return p;
    // r = d1 / d0 as a complex number
    const double rx = (d1.x * d0.x + d1.y * d0.y) / n, ry = (d1.y * d0.x - d1.x * d0.y) / n;
    return {a1.x + rx * q.x - ry * q.y, a1.y + ry * q.x + rx * q.y};
}

std::vector<Point> shifted(const std::vector<Point> &p, cv::Point by) {
    std::vector<Point> out;
    out.reserve(p.size());
    for (const Point &q : p) out.push_back({q.x - by.x, q.y - by.y});
    return out;
}

}  // namespace

TargetWarp::TargetWarp(const TargetFace &target, std::vector<geometry::Triangle> triangles, double border)
    : region_(target.region),
      fps_(target.fps),
      fapus_(target.fapus),
      eyeDistance_(target.eyeDistance),
      neutral_(shifted(target.control, target.region.tl())),
      base_(neutral_, std::move(triangles), target.region.size()),
      frame_(neutral_, {}, target.region.size()),
      turn_(target.fps, target.control, target.landmarks ? &*target.landmarks : nullptr) {
    const int b = static_cast<int>(std::ceil(border));
    inner_ = cv::Rect(b, b, std::max(1, region_.width - 2 * b), std::max(1, region_.height - 2 * b));
    movingPoint_ = movingPoints();
    // The lid points: each splits the triangle it lies in (the splits before it included).
    std::vector<geometry::Triangle> refined = base_.triangles();
    struct Eye {
        mpeg4::FeaturePointId upper, lower, pupil, outer, inner;
    };
    const Eye eyes[] = {{{3, 1}, {3, 3}, {3, 5}, {3, 7}, {3, 11}}, {{3, 2}, {3, 4}, {3, 6}, {3, 8}, {3, 12}}};
    const Point origin{double(region_.x), double(region_.y)};
    const bool ownLids = target.lids.size() == 8;
    for (std::size_t ei = 0; ei < 2; ++ei) {
        const Eye &e = eyes[ei];
        const std::size_t up = *mpeg4::productIndex(e.upper), lo = *mpeg4::productIndex(e.lower);
        const std::size_t pu = *mpeg4::productIndex(e.pupil);
        const std::size_t a = *mpeg4::productIndex(e.outer), b = *mpeg4::productIndex(e.inner);
        for (std::size_t li = 0; li < 2; ++li) {
            const std::size_t lid = li == 0 ? up : lo;
            const Point A = neutral_[a], B = neutral_[b], mid = 0.5 * (A + B), h = neutral_[lid] - mid;
            for (std::size_t side = 0; side < 2; ++side) {
                // The portrait's own lid points, or a third of the way in from each corner at the
                // lid FP's height over the corners' line (their mean is then the FP, as it is of
                // dlib's two).
                const Point p = ownLids ? target.lids[4 * ei + 2 * li + side] - origin
                                        : A + (side == 0 ? 1.0 / 3 : 2.0 / 3) * (B - A) + h;
                MeshPoint l;
                l.lid = lid, l.cornerA = a, l.cornerB = b, l.eye = {up, lo, pu};
                placePoint(p, l, refined);
            }
        }
    }
    placeJawPoints(target, refined);
    base_ = geometry::PiecewiseAffineWarp(neutral_, std::move(refined), region_.size());
    const std::vector<bool> &moving = movingPoint_;
    const auto &tris = base_.triangles();
    for (std::size_t i = 0; i < tris.size(); ++i) {
        bool m = false;
        for (int v : tris[i]) m = m || (static_cast<std::size_t>(v) < moving.size() && moving[static_cast<std::size_t>(v)]);
        if (m) {
            moving_.push_back(static_cast<int>(i));
            movingTris_.push_back(tris[i]);
        }
    }
    frame_ = geometry::PiecewiseAffineWarp(neutral_, movingTris_, region_.size());
}

void TargetWarp::placeJawPoints(const TargetFace &target,
                                std::vector<geometry::Triangle> &refined) {
    const std::size_t chin = *mpeg4::productIndex({2, 1});
    const auto &sides = kJawSides;
    const Point c = neutral_[chin], axis = neutral_[sides[1]] - neutral_[sides[0]];
    const double len = norm(axis);
    if (!(len > 0)) return;
    const Point u = axis / len, down{-u.y, u.x};
    auto dot = [](Point a, Point b) { return a.x * b.x + a.y * b.y; };
    std::vector<Point> line;
    if (target.jaw.size() == 17) {
        const Point origin{double(region_.x), double(region_.y)};
        for (std::size_t k = 4; k <= 12; ++k) {
            if (k != 8) line.push_back(target.jaw[k] - origin);
        }
    } else {
        // compositeAlpha's rounded jaw: a quadratic from each jaw-side point to the chin, halfway
        // between the straight edge and the corner below the jaw-side point.
        for (const std::size_t j : sides) {
            const Point jp = neutral_[j], corner = jp + dot(c - jp, down) * down;
            const Point q = 0.5 * corner + 0.25 * (jp + c);
            for (const double t : {1.0 / 3, 2.0 / 3})
                line.push_back((1 - t) * (1 - t) * jp + 2 * t * (1 - t) * q + t * t * c);
        }
    }
    for (const Point &p : line) {
        const double x = dot(p - c, u);
        const std::size_t side = x < 0 ? sides[0] : sides[1];
        const double f = x / dot(neutral_[side] - c, u);
        // Between the chin and the jaw-side point, and below it (above, the jaw line is the
        // cheek's).
        if (!(f > 0 && f < 1) || !(dot(p - neutral_[side], down) > 0)) continue;
        const Point edge = c - neutral_[side];
        MeshPoint l;
        l.jaw = true, l.side = side;
        l.alpha = std::clamp(dot(p - neutral_[side], edge) / dot(edge, edge), 0.0, 1.0);
        placePoint(p, l, refined);
    }
}

void TargetWarp::placePoint(Point p, MeshPoint l, std::vector<geometry::Triangle> &refined) {
    auto at = [&](int v) { return neutral_[static_cast<std::size_t>(v)]; };
    // The triangle the point lies deepest in (its least barycentric weight the largest).
    std::size_t k = refined.size();
    std::array<double, 3> w{};
    double wl = -kSliverWeight;
    for (std::size_t m = 0; m < refined.size(); ++m) {
        const geometry::Triangle &t = refined[m];
        const auto b = barycentric(p, at(t[0]), at(t[1]), at(t[2]));
        if (!b) continue;
        const double least = std::min({(*b)[0], (*b)[1], (*b)[2]});
        if (least >= wl) k = m, w = *b, wl = least;
    }
    if (k == refined.size()) return;  // outside the mesh
    {
        const geometry::Triangle tri = refined[k];
        const auto least = static_cast<std::size_t>(std::min_element(w.begin(), w.end()) - w.begin());
        const int v = static_cast<int>(neutral_.size());
        if (wl >= kSliverWeight) {
            // Well inside: the triangle is split at the point.
            l.triangle = tri;
            l.bary = w;
            points_.push_back(l);
            neutral_.push_back(p);
            movingPoint_.push_back(true);
            refined[k] = {tri[0], tri[1], v};
            refined.push_back({tri[1], tri[2], v});
            refined.push_back({tri[2], tri[0], v});
            return;
        }
        // Near the edge opposite the least weight (a lower lid's triangles hug the lid): the point
        // goes onto that edge, well inside it, and both triangles that share the edge are split.
        const int i = tri[(least + 1) % 3], j = tri[(least + 2) % 3];
        const Point e = at(j) - at(i);
        const double len2 = e.x * e.x + e.y * e.y;
        if (!(len2 > 0)) return;
        const double s = ((p.x - at(i).x) * e.x + (p.y - at(i).y) * e.y) / len2;
        if (s < kSliverWeight || s > 1 - kSliverWeight) return;  // near a vertex: not placed
        const Point q = at(i) + s * e;
        std::vector<std::size_t> sharing;
        for (std::size_t m = 0; m < refined.size(); ++m) {
            int hits = 0;
            for (int c : refined[m]) hits += (c == i || c == j);
            if (hits == 2) sharing.push_back(m);
        }
        // Each half of a split triangle has s or 1 - s of its area, as a triangle's split above
        // has its weights.
        l.triangle = {i, j, tri[least]};
        l.bary = {1 - s, s, 0};
        points_.push_back(l);
        neutral_.push_back(q);
        movingPoint_.push_back(true);
        for (std::size_t m : sharing) {
            const geometry::Triangle t = refined[m];
            // Replace the vertex j by v in one half and i by v in the other, keeping the orientation.
            geometry::Triangle first = t, second = t;
            for (int c = 0; c < 3; ++c) {
                if (t[static_cast<std::size_t>(c)] == j) first[static_cast<std::size_t>(c)] = v;
                if (t[static_cast<std::size_t>(c)] == i) second[static_cast<std::size_t>(c)] = v;
            }
            refined[m] = first;
            refined.push_back(second);
        }
        return;
    }
}

std::vector<Point> TargetWarp::movedControl(const mpeg4::FapVector &faps) const {
    mpeg4::FeaturePoints moved = mpeg4::applyFaps(fps_, fapus_, faps);
    cornersNoFurtherIn(moved, fps_);
    lipSidesWithTheCorners(moved, fps_);
    roundLowerLip(moved, fps_, eyeDistance_);
    chinWithTheLowerLip(moved, fps_);
    std::vector<Point> out(neutral_.begin(), neutral_.begin() + texture::kControlCount);
    const double x0 = region_.x + inner_.x, y0 = region_.y + inner_.y;
    const double x1 = x0 + inner_.width - 1, y1 = y0 + inner_.height - 1;
    for (std::size_t i = 0; i < mpeg4::kFpCount; ++i) {
        const Point n = fps_[i];
        Point p = moved[i];
        // Held inside the region's interior, but never pulled from where the neutral FP is.
        p.x = std::clamp(p.x, std::min(x0, n.x), std::max(x1, n.x));
        p.y = std::clamp(p.y, std::min(y0, n.y), std::max(y1, n.y));
        out[i] = p;
    }
    followLids(out, fps_, {3, 1}, {3, 3}, {3, 5});
    followLids(out, fps_, {3, 2}, {3, 4}, {3, 6});
    for (std::size_t i = mpeg4::kFpCount; i < out.size(); ++i) out[i] = {out[i].x + region_.x, out[i].y + region_.y};
    const std::size_t chin = *mpeg4::productIndex({2, 1});
    const Point jaw = kJawSideShare * (out[chin] - fps_[chin]);
    for (const std::size_t j : kJawSides) {
        out[j] += jaw;
    }
    return out;
}

namespace {

// Whether every triangle of `turned` keeps the orientation it has in `before`: a flipped
// triangle is a fold in the picture. A triangle may get thin: the side of the nose the face
// turns away from does, as a real one hides behind the tip. Slivers at rest are left out (the
// lips of a closed mouth, whose height is a few hundredths of their width): their flip shows
// nothing (the mouth is drawn over them when it opens).
bool keepsItsTriangles(const std::vector<Point> &before, const std::vector<Point> &turned,
                       const std::vector<geometry::Triangle> &triangles) {
    constexpr double kSliver = 0.05;  // twice the area over the longest edge squared
    auto area2 = [](const std::vector<Point> &p, const geometry::Triangle &t) {
        return geometry::signedArea2(p[static_cast<std::size_t>(t[0])], p[static_cast<std::size_t>(t[1])],
                                     p[static_cast<std::size_t>(t[2])]);
    };
    for (const geometry::Triangle &t : triangles) {
        const double a0 = area2(before, t), a1 = area2(turned, t);
        double edge2 = 0;
        for (int k = 0; k < 3; ++k) {
            const Point d = before[static_cast<std::size_t>(t[k])] - before[static_cast<std::size_t>(t[(k + 1) % 3])];
            edge2 = std::max(edge2, d.x * d.x + d.y * d.y);
        }
        if (!(std::abs(a0) > kSliver * edge2)) continue;  // a sliver already
        if (!(a1 / a0 > 0)) return false;
    }
    return true;
}

}  // namespace

std::vector<Point> TargetWarp::movedControl(const mpeg4::FapVector &faps, const HeadPose &head) const {
    std::vector<Point> out = movedControl(faps);
    turnScale_ = 1;
    if (head.still()) return out;
    std::vector<Point> turned = turn_.turned(out, head);
    // The mesh the warp uses has the lid points (extended() places them in any frame).
    const auto &tris = base_.triangles();
    const std::vector<Point> before = extended(out, true);
    if (keepsItsTriangles(before, extended(turned, true), tris)) return turned;
    // The largest share of the yaw and pitch that folds nothing, to 1/1024.
    double lo = 0, hi = 1;
    for (int i = 0; i < 10; ++i) {
        const double mid = 0.5 * (lo + hi);
        const auto t = turn_.turned(out, {head.roll, mid * head.yaw, mid * head.pitch});
        if (keepsItsTriangles(before, extended(t, true), tris)) lo = mid;
        else hi = mid;
    }
    turnScale_ = lo;
    return turn_.turned(out, {head.roll, lo * head.yaw, lo * head.pitch});
}

std::vector<Point> TargetWarp::extended(const std::vector<Point> &control, bool own) const {
    std::vector<Point> out = control;
    out.reserve(neutral_.size());
    // Where the mesh alone carries each point, with the lids at rest (destinations), to place
    // the later mesh points from.
    std::vector<Point> carried = control;
    const std::size_t chin = *mpeg4::productIndex({2, 1});
    const std::size_t eyeA = *mpeg4::productIndex({3, 7}), eyeB = *mpeg4::productIndex({3, 8});
    for (const MeshPoint &l : points_) {
        const Point a = control[l.cornerA], b = control[l.cornerB];
        const Point a0 = neutral_[l.cornerA], b0 = neutral_[l.cornerB];
        auto atRest = [&](std::size_t v) {
            if (!own) return out[v];
            if (!l.jaw && (v == l.eye[0] || v == l.eye[1] || v == l.eye[2]))
                return alongCorners(neutral_[v], a0, b0, a, b);
            return carried[v];
        };
        Point p;
        for (int i = 0; i < 3; ++i) p += l.bary[static_cast<std::size_t>(i)] * atRest(static_cast<std::size_t>(l.triangle[static_cast<std::size_t>(i)]));
        carried.push_back(p);
        if (own && l.jaw) {
            // Carried along the edge from its jaw-side point to the chin (rigid with a tilted or
            // scaled face, nearly so with a turned one), and rounded by the jaw's own opening:
            // that edge's change beyond the face's similarity (taken from the eyes' outer corners,
            // which no FAP moves), most at the edge's middle.
            const Point s0 = neutral_[l.side], c0 = neutral_[chin];
            const Point e0 = neutral_[eyeA], f0 = neutral_[eyeB], e = control[eyeA],
                        f = control[eyeB];
            const Point opened = (control[chin] - control[l.side]) -
                                 (alongCorners(c0, e0, f0, e, f) - alongCorners(s0, e0, f0, e, f));
            p = alongCorners(neutral_[out.size()], s0, c0, control[l.side], control[chin]) +
                l.alpha * (1 - l.alpha) * opened;
        } else if (own) {
            p += kLidSideShare * (control[l.lid] - alongCorners(neutral_[l.lid], a0, b0, a, b));
        }
        out.push_back(p);
    }
    if (!own || points_.empty()) return out;
    // A lid point whose triangles would fold (a lid shut past its corners' line) stays where the
    // mesh carries it. A jaw point gives up its own movement by halves until nothing folds (the
    // jaw line near the chin against 2.10 on a short chin), then the rest of it.
    const auto &tris = base_.triangles();
    const std::vector<Point> wanted = out;
    std::vector<double> share(out.size(), 1.0);
    for (int pass = 0; pass < 8; ++pass) {
        const std::vector<int> flipped = geometry::flippedTriangles(tris, neutral_, out, 0.1);
        if (flipped.empty()) break;
        std::vector<bool> seen(out.size(), false);
        for (const int k : flipped) {
            for (const int v : tris[static_cast<std::size_t>(k)]) {
                const auto i = static_cast<std::size_t>(v);
                if (i < control.size() || seen[i]) continue;
                seen[i] = true;
                share[i] = points_[i - control.size()].jaw && pass < 6 ? 0.5 * share[i] : 0.0;
                out[i] = carried[i] + share[i] * (wanted[i] - carried[i]);
            }
        }
    }
    return out;
}

void TargetWarp::setDestination(const std::vector<Point> &control) {
    dst_ = extended(shifted(control, region_.tl()), true);
    const std::vector<Point> &dst = dst_;
    moved_ = fullWarp_ = false;
    for (std::size_t i = 0; i < dst.size(); ++i) {
        if (dst[i] == neutral_[i]) continue;
        moved_ = true;
        if (i >= movingPoint_.size() || !movingPoint_[i]) fullWarp_ = true;
    }
    if (fullWarp_) {
        if (!full_) full_.emplace(dst, base_.triangles(), region_.size());
        else full_->rebuild(dst);
    } else if (moved_) {
        frame_.rebuild(dst);
    }
}

CachedMaps TargetWarp::cache(std::vector<Point> source) const {
    CachedMaps c;
    c.source = extended(source, false);
    base_.maps(c.source, c.x, c.y);
    return c;
}

void TargetWarp::maps(const CachedMaps &cached, cv::Mat &mapX, cv::Mat &mapY) const {
    if (fullWarp_) return full_->maps(cached.source, mapX, mapY);
    cached.x.copyTo(mapX);
    cached.y.copyTo(mapY);
    if (moved_) frame_.mapsInto(cached.source, mapX, mapY);
}

void TargetWarp::maps(const std::vector<Point> &source, cv::Mat &mapX, cv::Mat &mapY) const {
    const std::vector<Point> all = extended(source, false);
    if (fullWarp_) return full_->maps(all, mapX, mapY);
    base_.maps(all, mapX, mapY);
    if (moved_) frame_.mapsInto(all, mapX, mapY);
}

void compositeRegion(const cv::Mat &warped, const cv::Mat &base, cv::Mat &out) {
    for (int y = 0; y < base.rows; ++y) {
        const uchar *w = warped.ptr<uchar>(y), *b = base.ptr<uchar>(y);
        uchar *o = out.ptr<uchar>(y);
        for (int x = 0; x < base.cols; ++x) {
            const unsigned a = w[4 * x + 3];
            // Most of the region is outside the face (0) or inside it (255).
            if (a == 0) {
                o[3 * x] = b[3 * x], o[3 * x + 1] = b[3 * x + 1], o[3 * x + 2] = b[3 * x + 2];
                continue;
            }
            if (a == 255) {
                o[3 * x] = w[4 * x], o[3 * x + 1] = w[4 * x + 1], o[3 * x + 2] = w[4 * x + 2];
                continue;
            }
            for (int c = 0; c < 3; ++c) {
                // (v + 128 + ((v + 128) >> 8)) >> 8 is v / 255 rounded, exactly, for v <= 65025.
                const unsigned v = b[3 * x + c] * (255 - a) + w[4 * x + c] * a + 128;
                o[3 * x + c] = static_cast<uchar>((v + (v >> 8)) >> 8);
            }
        }
    }
}

}  // namespace ftd::synth
