#include "bplbm/dem/walls.hpp"

#include <cmath>
#include <stdexcept>

namespace bplbm::dem {

Wall Wall::line(Vec2 point, Vec2 inward_normal) {
  const double len = norm(inward_normal);
  if (!(len > 0.0) || !std::isfinite(len) || !std::isfinite(point.x) || !std::isfinite(point.y))
    throw std::invalid_argument("wall line: the normal must be non-zero and the point and normal finite");
  Wall w;
  w.kind = Kind::kLine;
  w.p0 = point;
  w.p1 = point;
  w.normal = (1.0 / len) * inward_normal;
  return w;
}

Wall Wall::circle(Vec2 centre, double radius, double radius_rate) {
  if (!std::isfinite(centre.x) || !std::isfinite(centre.y) || !std::isfinite(radius) ||
      !std::isfinite(radius_rate) || radius < 0.0)
    throw std::invalid_argument("wall circle: the centre, radius and rate must be finite, the radius >= 0");
  Wall w;
  w.kind = Kind::kCircle;
  w.p0 = centre;
  w.p1 = centre;
  w.radius = radius;
  w.radius_rate = radius_rate;
  return w;
}

Wall Wall::segment(Vec2 a, Vec2 b) {
  for (double v : {a.x, a.y, b.x, b.y})
    if (!std::isfinite(v)) throw std::invalid_argument("wall segment: non-finite end point");
  if (!(norm2(b - a) > 0.0)) throw std::invalid_argument("wall segment: the two ends coincide");
  Wall w;
  w.kind = Kind::kSegment;
  w.p0 = a;
  w.p1 = b;
  return w;
}

std::vector<Wall> box_walls(double x0, double y0, double x1, double y1) {
  return {Wall::line({x0, 0.0}, {1.0, 0.0}), Wall::line({x1, 0.0}, {-1.0, 0.0}),
          Wall::line({0.0, y0}, {0.0, 1.0}), Wall::line({0.0, y1}, {0.0, -1.0})};
}

}  // namespace bplbm::dem
