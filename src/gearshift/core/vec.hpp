// Small fixed-size value types for the control tick: no allocation, constexpr
// where possible, readable like the equations they implement.
#pragma once

#include <cmath>

namespace gearshift {

struct Vec2 {
  double x{0.0};
  double y{0.0};

  constexpr Vec2 operator+(const Vec2& o) const noexcept { return {x + o.x, y + o.y}; }
  constexpr Vec2 operator-(const Vec2& o) const noexcept { return {x - o.x, y - o.y}; }
  constexpr Vec2 operator-() const noexcept { return {-x, -y}; }
  constexpr Vec2 operator*(double s) const noexcept { return {x * s, y * s}; }
  constexpr Vec2 operator/(double s) const noexcept { return {x / s, y / s}; }
  constexpr Vec2& operator+=(const Vec2& o) noexcept {
    x += o.x;
    y += o.y;
    return *this;
  }
  constexpr Vec2& operator-=(const Vec2& o) noexcept {
    x -= o.x;
    y -= o.y;
    return *this;
  }
  constexpr bool operator==(const Vec2&) const noexcept = default;
};

constexpr Vec2 operator*(double s, const Vec2& v) noexcept { return v * s; }
constexpr double dot(const Vec2& a, const Vec2& b) noexcept { return a.x * b.x + a.y * b.y; }
inline double norm(const Vec2& v) noexcept { return std::hypot(v.x, v.y); }
inline bool is_finite(const Vec2& v) noexcept { return std::isfinite(v.x) && std::isfinite(v.y); }

struct Vec3 {
  double x{0.0};
  double y{0.0};
  double z{0.0};

  constexpr Vec3 operator+(const Vec3& o) const noexcept { return {x + o.x, y + o.y, z + o.z}; }
  constexpr Vec3 operator-(const Vec3& o) const noexcept { return {x - o.x, y - o.y, z - o.z}; }
  constexpr Vec3 operator*(double s) const noexcept { return {x * s, y * s, z * s}; }
  constexpr Vec3 operator/(double s) const noexcept { return {x / s, y / s, z / s}; }
  constexpr bool operator==(const Vec3&) const noexcept = default;
};

constexpr Vec3 operator*(double s, const Vec3& v) noexcept { return v * s; }
constexpr double dot(const Vec3& a, const Vec3& b) noexcept {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
constexpr Vec3 cross(const Vec3& a, const Vec3& b) noexcept {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(const Vec3& v) noexcept { return std::sqrt(dot(v, v)); }

// Row-major 2x2 matrix: [[a, b], [c, d]].
struct Mat2 {
  double a{0.0};
  double b{0.0};
  double c{0.0};
  double d{0.0};

  constexpr Vec2 operator*(const Vec2& v) const noexcept {
    return {a * v.x + b * v.y, c * v.x + d * v.y};
  }
  constexpr Mat2 transposed() const noexcept { return {a, c, b, d}; }
  constexpr double determinant() const noexcept { return a * d - b * c; }
  // Caller guarantees a non-singular matrix (checked by the kinematics workspace).
  constexpr Mat2 inverse() const noexcept {
    const double inv_det = 1.0 / determinant();
    return {d * inv_det, -b * inv_det, -c * inv_det, a * inv_det};
  }
};

// 3x2 matrix stored as two columns (each the partial derivative of a 3-vector
// with respect to one of two coordinates).
struct Mat32 {
  Vec3 col0{};
  Vec3 col1{};

  constexpr Vec3 operator*(const Vec2& v) const noexcept { return col0 * v.x + col1 * v.y; }
  // Transpose times a 3-vector: the virtual-work map from a 3-D force to the
  // two generalized forces.
  constexpr Vec2 transpose_times(const Vec3& f) const noexcept {
    return {dot(col0, f), dot(col1, f)};
  }
};

}  // namespace gearshift
