// Rigid walls for particle-wall contacts (docs/model.md §6.7): infinite lines with an inward normal
// (one-sided), line segments (two-sided, with rounded ends), and circles that keep the discs outside (a
// cavity constraint), whose radius may change with a given rate. Kernel part inline: no allocation.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "bplbm/dem/vec2.hpp"

namespace bplbm::dem {

struct Wall {
  enum class Kind : std::uint8_t { kLine, kSegment, kCircle };
  Kind kind = Kind::kLine;
  Vec2 p0{}, p1{};           // line: p0 a point on it; segment: its ends; circle: p0 its centre
  Vec2 normal{};             // line: unit normal pointing into the domain; segment: unused
  double radius = 0.0;       // circle [m], >= 0 (0: no contact)
  double radius_rate = 0.0;  // circle: dR/dt [m/s], the surface's outward speed (for the dashpot)

  /// Infinite line through `point` bounding the half plane that `inward_normal` points into. Throws
  /// std::invalid_argument for a zero or non-finite normal.
  static Wall line(Vec2 point, Vec2 inward_normal);
  /// Segment from a to b, acting on both sides and at its ends. Throws std::invalid_argument if a == b.
  static Wall segment(Vec2 a, Vec2 b);
  /// Circle of `radius` >= 0 around `centre` that keeps discs outside it; `radius_rate` = dR/dt. Throws
  /// std::invalid_argument for non-finite or negative values.
  static Wall circle(Vec2 centre, double radius, double radius_rate = 0.0);
};

/// The four one-sided lines around [x0, x1] x [y0, y1], normals inward, in the order left, right, bottom,
/// top.
std::vector<Wall> box_walls(double x0, double y0, double x1, double y1);

/// Where a disc centre sees the wall: unit normal from the wall to the centre, signed distance [m] and the
/// velocity of the wall's surface there [m/s].
struct WallPoint {
  Vec2 n{};
  double distance = 0.0;
  Vec2 velocity{};
};

inline WallPoint wall_point(const Wall& w, Vec2 centre) {
  if (w.kind == Wall::Kind::kLine) return {w.normal, dot(centre - w.p0, w.normal)};
  if (w.kind == Wall::Kind::kCircle) {
    const Vec2 d = centre - w.p0;
    const double dist = norm(d);
    if (w.radius <= 0.0) return {Vec2{1.0, 0.0}, 1e300, {}};  // shrunk away: never touches
    const Vec2 n = dist > 0.0 ? (1.0 / dist) * d : Vec2{1.0, 0.0};
    return {n, dist - w.radius, w.radius_rate * n};
  }
  const Vec2 e = w.p1 - w.p0;
  const double s = std::clamp(dot(centre - w.p0, e) / norm2(e), 0.0, 1.0);
  const Vec2 d = centre - (w.p0 + s * e);
  const double dist = norm(d);
  if (dist > 0.0) return {(1.0 / dist) * d, dist};
  return {(1.0 / norm(e)) * perp(e), 0.0};  // centre on the segment: its left normal
}

}  // namespace bplbm::dem
