#include "bplbm/scenes/wellbore.hpp"

#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "alternatives.hpp"
#include "bplbm/core/log.hpp"

namespace bplbm::scenes {
namespace {

using core::Config;
using core::format;

std::vector<double> point(const Config& cfg, const char* key, std::size_t n) {
  if (!cfg.given(key)) cfg.fail(key, "required by analysis.type = \"wellbore\"");
  return detail::fixed_list(cfg, key, n);
}

}  // namespace

analysis::WellboreParams read_wellbore_input(const Config& cfg) {
  const std::vector<double> cavity = point(cfg, "analysis.cavity", 3);
  if (!(cavity[2] > 0.0)) cfg.fail("analysis.cavity", "the radius must be positive");
  const std::vector<double> pa = point(cfg, "analysis.probe_a", 2), pb = point(cfg, "analysis.probe_b", 2);
  const double lx = cfg.real("domain.length_x"), ly = cfg.real("domain.length_y");
  for (const auto& [key, v] : {std::pair{"analysis.probe_a", pa}, std::pair{"analysis.probe_b", pb}}) {
    if (!(v[0] >= 0.0 && v[0] < lx && v[1] >= 0.0 && v[1] < ly))
      cfg.fail(key, format("(%g, %g) m lies outside the domain", v[0], v[1]));
  }
  return {cavity[0], cavity[1], cavity[2], pa[0], pa[1], pb[0], pb[1]};
}

}  // namespace bplbm::scenes
