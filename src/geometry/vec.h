// Small value types of the geometry module: 2-D and 3-D vectors of doubles and
// RGB triples. Exactness, where it matters, is CGAL's business (see
// polygon2_cgal.cpp and the mesh module); these are the plain-double types.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <ostream>

namespace penumbra {

struct Vec2 {
  double x = 0, y = 0;
  Vec2() = default;
  Vec2(double x_, double y_) : x(x_), y(y_) {}
  Vec2 operator+(const Vec2& o) const { return {x + o.x, y + o.y}; }
  Vec2 operator-(const Vec2& o) const { return {x - o.x, y - o.y}; }
  Vec2 operator*(double s) const { return {x * s, y * s}; }
  bool operator==(const Vec2& o) const = default;
};
inline double dot(const Vec2& a, const Vec2& b) { return a.x * b.x + a.y * b.y; }
inline double cross(const Vec2& a, const Vec2& b) { return a.x * b.y - a.y * b.x; }
inline double length(const Vec2& a) { return std::sqrt(dot(a, a)); }

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3() = default;
  Vec3(double x_, double y_, double z_) : x(x_), y(y_), z(z_) {}
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator-() const { return {-x, -y, -z}; }
  Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  Vec3 operator/(double s) const { return {x / s, y / s, z / s}; }
  Vec3& operator+=(const Vec3& o) {
    x += o.x;
    y += o.y;
    z += o.z;
    return *this;
  }
  double operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  bool operator==(const Vec3& o) const = default;
};
inline Vec3 operator*(double s, const Vec3& v) { return v * s; }
inline double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(const Vec3& a) { return std::sqrt(dot(a, a)); }
inline double length_squared(const Vec3& a) { return dot(a, a); }
inline Vec3 normalize(const Vec3& a) { return a / length(a); }
inline Vec3 min(const Vec3& a, const Vec3& b) {
  return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
inline Vec3 max(const Vec3& a, const Vec3& b) {
  return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}
inline bool is_finite(const Vec3& a) {
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}
inline std::ostream& operator<<(std::ostream& o, const Vec3& v) {
  return o << "(" << v.x << ", " << v.y << ", " << v.z << ")";
}
inline std::ostream& operator<<(std::ostream& o, const Vec2& v) {
  return o << "(" << v.x << ", " << v.y << ")";
}

// One value per colour channel (red, green, blue).
struct Rgb {
  std::array<double, 3> c{0, 0, 0};
  Rgb() = default;
  Rgb(double r, double g, double b) : c{r, g, b} {}
  static Rgb all(double v) { return {v, v, v}; }
  double& operator[](int i) { return c[i]; }
  double operator[](int i) const { return c[i]; }
  Rgb operator+(const Rgb& o) const { return {c[0] + o[0], c[1] + o[1], c[2] + o[2]}; }
  Rgb operator-(const Rgb& o) const { return {c[0] - o[0], c[1] - o[1], c[2] - o[2]}; }
  Rgb operator*(const Rgb& o) const { return {c[0] * o[0], c[1] * o[1], c[2] * o[2]}; }
  Rgb operator*(double s) const { return {c[0] * s, c[1] * s, c[2] * s}; }
  Rgb& operator+=(const Rgb& o) {
    for (int i = 0; i < 3; ++i) c[i] += o[i];
    return *this;
  }
  double max_component() const { return std::max({c[0], c[1], c[2]}); }
  bool is_zero() const { return c[0] == 0 && c[1] == 0 && c[2] == 0; }
  bool operator==(const Rgb& o) const = default;
};

struct Bounds3 {
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  void extend(const Vec3& p) {
    lo = min(lo, p);
    hi = max(hi, p);
  }
  void extend(const Bounds3& b) {
    lo = min(lo, b.lo);
    hi = max(hi, b.hi);
  }
  bool empty() const { return lo.x > hi.x; }
  Vec3 diagonal() const { return hi - lo; }
  // Corner k in 0..7: bit 0 picks hi.x over lo.x, bit 1 hi.y, bit 2 hi.z.
  Vec3 corner(int k) const { return {(k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z}; }
  bool overlaps(const Bounds3& b) const {
    return lo.x <= b.hi.x && b.lo.x <= hi.x && lo.y <= b.hi.y && b.lo.y <= hi.y &&
           lo.z <= b.hi.z && b.lo.z <= hi.z;
  }
};

// The squared distance from x to the nearest point of box b (0 inside).
inline double distance_squared(const Bounds3& b, const Vec3& x) {
  double s = 0;
  for (int i = 0; i < 3; ++i) {
    const double d = std::max({b.lo[i] - x[i], 0.0, x[i] - b.hi[i]});
    s += d * d;
  }
  return s;
}

// The range [lo, hi] of dot(y - point, normal) over the points y of box b
// (normal not necessarily unit): its centre's value minus and plus its
// half-extent along the normal.
inline void plane_range(const Bounds3& b, const Vec3& point, const Vec3& normal, double& lo,
                        double& hi) {
  const Vec3 c = (b.lo + b.hi) * 0.5, e = (b.hi - b.lo) * 0.5;
  const double d = dot(c - point, normal);
  const double r = std::abs(normal.x) * e.x + std::abs(normal.y) * e.y + std::abs(normal.z) * e.z;
  lo = d - r;
  hi = d + r;
}

constexpr double kPi = 3.14159265358979323846;

}  // namespace penumbra
