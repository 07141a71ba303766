#pragma once
// Point: a 2D position in image coordinates (pixels, x to the image's right, y down), the one
// coordinate system the core uses. MPEG-4's y-up model space appears only where FAP directions
// are defined (core/mpeg4/fap_table.hpp), so the flip lives in one place.

#include <cmath>

namespace ftd {

struct Point {
    double x = 0.0;
    double y = 0.0;

    Point &operator+=(Point o) { x += o.x; y += o.y; return *this; }
    Point &operator-=(Point o) { x -= o.x; y -= o.y; return *this; }
    friend Point operator+(Point a, Point b) { return {a.x + b.x, a.y + b.y}; }
    friend Point operator-(Point a, Point b) { return {a.x - b.x, a.y - b.y}; }
    friend Point operator*(double s, Point p) { return {s * p.x, s * p.y}; }
    friend Point operator*(Point p, double s) { return {s * p.x, s * p.y}; }
    friend Point operator/(Point p, double s) { return {p.x / s, p.y / s}; }
    friend bool operator==(Point a, Point b) { return a.x == b.x && a.y == b.y; }
    friend bool operator!=(Point a, Point b) { return !(a == b); }
};

inline double norm(Point p) { return std::hypot(p.x, p.y); }
inline double distance(Point a, Point b) { return norm(a - b); }

}  // namespace ftd
