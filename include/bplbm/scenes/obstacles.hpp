// Fixed obstacles ([obstacles], [coupling] keys) and the cylinder analysis (drag and lift coefficients,
// pressure drop between two probes, recirculation length), docs/model.md §5 and §11.2.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "bplbm/analysis/cylinder.hpp"
#include "bplbm/core/config.hpp"
#include "bplbm/core/units.hpp"
#include "bplbm/coupling/coverage.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::scenes {

struct Obstacles {
  std::vector<coupling::SolidDisc>
      discs;                     // lattice units, as the fluid sees them (hydraulic radius), at t = 0
  std::vector<bool> moving;      // translates (prescribed velocity); a spinning disc stays "fixed"
  std::vector<double> radius_m;  // the discs' own radii
  std::int64_t grow_steps = 0;   // the discs grow to their size over these first steps
  coupling::Weighting weighting = coupling::Weighting::kLinear;
};

/// Reads [obstacles] and [coupling]; throws core::InputError for lists of unequal length, discs outside the
/// domain, or moving discs that leave it (or come within a cell of a non-periodic side) before `end_time_s`.
Obstacles read_obstacles(const core::Config& cfg, const core::Units& units, double length_x, double length_y,
                         double end_time_s);

/// Covers the fluid's owned cells with the obstacles. Fixed discs are covered once; when some discs move
/// (or grow), returns the stage that moves them (x = x0 + u t) and re-covers the cells before each step
/// ("coupling", or "coupling_grow"), else an empty stage. `positions` (may be null) receives the discs'
/// current state for the analysis. Throws core::InputError naming obstacles.x when a disc covers a pressure
/// or velocity boundary node.
run::Stage install_obstacles(const core::Config& cfg, const Obstacles& obstacles, lbm::Fluid& fluid,
                             double tau, std::shared_ptr<std::vector<coupling::SolidDisc>> positions);

/// The cylinder analysis' parameters for obstacle 0: analysis.reference_velocity [m/s] and the optional
/// pressure probes. Throws core::InputError naming analysis.type without an obstacle.
analysis::CylinderParams read_cylinder(const core::Config& cfg, const Obstacles& obstacles);

}  // namespace bplbm::scenes
