// Boundaries of the rectangular lattice (docs/model.md §4): periodic, half-way bounce-back walls, Zou–He
// pressure and velocity (Zou & He 1997) on a whole side or a segment of it, parabolic velocity inlet,
// zero-gradient outflow.
//
// Each step, after the halo exchange, fill() writes the ghost populations that stream into the domain
// across a wall or outflow side (a precomputed list of copies; receiver-based, so corners are consistent:
// a population crossing a wall side is bounced back at its receiving cell). The Zou–He nodes (the first
// cell layer inside an open segment, zou_he.hpp) are updated by the bulk kernels as they reach them, with
// their unknown populations reconstructed from the prescribed density or velocity.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "bplbm/core/name_table.hpp"
#include "bplbm/lbm/populations.hpp"
#include "bplbm/lbm/zou_he.hpp"
#include "bplbm/parallel/decomposition.hpp"

namespace bplbm::lbm {

/// Boundary types of a side by name (key boundary.<side>.type).
enum class SideType { kPeriodic, kWall, kPressure, kVelocity, kParabolic, kOutflow };
inline constexpr core::NameTable<SideType, 6> kSideTypes{{
    {"periodic", SideType::kPeriodic, "what leaves across the opposite side comes in"},
    {"wall", SideType::kWall, "half-way bounce-back"},
    {"pressure", SideType::kPressure, "Zou-He node at a prescribed density (Zou & He 1997)"},
    {"velocity", SideType::kVelocity, "Zou-He node at a prescribed velocity (Zou & He 1997)"},
    {"parabolic", SideType::kParabolic, "Zou-He velocity inlet with a parabolic profile along the segment"},
    {"outflow", SideType::kOutflow, "zero gradient: the populations of the next cell inwards come in"},
}};
static_assert(core::names_are_unique(kSideTypes));

/// How a pressure side's nodes are set (key boundary.<side>.pressure_scheme; SideSpec::equilibrium).
enum class PressureScheme { kZouHe, kEquilibrium };
inline constexpr core::NameTable<PressureScheme, 2> kPressureSchemes{{
    {"zou-he", PressureScheme::kZouHe,
     "Zou & He 1997: the unknown populations from the known ones, exact density"},
    {"equilibrium", PressureScheme::kEquilibrium,
     "the node is set to the equilibrium of the prescribed density and its Zou-He normal velocity every "
     "step: more dissipative, stable where strong outflow jets at tau -> 1/2 make Zou-He blow up, e.g. a "
     "well segment"},
}};
static_assert(core::names_are_unique(kPressureSchemes));

/// Type of a lattice cell for output (the integers of the cell_type field).
enum class CellType : std::int32_t {
  kFluid = 0,
  kNextToWall = 1,    // a population streams in across a wall side (bounce-back)
  kPressureNode = 2,  // Zou-He (or equilibrium) node of a pressure side
  kVelocityNode = 3,  // Zou-He node of a velocity or parabolic side
  kOutflow = 4,       // a population streams in across an outflow segment
};
inline constexpr core::NameTable<CellType, 5> kCellTypes{{
    {"fluid", CellType::kFluid, "fluid"},
    {"wall", CellType::kNextToWall, "next to a wall"},
    {"pressure", CellType::kPressureNode, "pressure node"},
    {"velocity", CellType::kVelocityNode, "velocity node"},
    {"outflow", CellType::kOutflow, "outflow"},
}};
/// The meaning of the cell_type values, from kCellTypes: "0 fluid, 1 next to a wall, 2 pressure node,
/// 3 velocity node, 4 outflow".
std::string cell_type_legend();

const char* side_name(Side side);
const char* side_type_name(SideType type);  // kSideTypes' name

/// One side of the domain, in lattice units. An open type (pressure, velocity, parabolic, outflow) applies
/// to the cells [segment_begin, segment_end) along the side (x for bottom/top, y for left/right); the rest of
/// the side is a wall.
struct SideSpec {
  SideType type = SideType::kWall;
  std::int64_t segment_begin = 0, segment_end = 0;
  double density = 1.0;                       // pressure: lattice density rho = 1 + p / (rho c_s^2)
  bool equilibrium = false;                   // pressure: the node is set to equilibrium (else Zou-He)
  double velocity_x = 0.0, velocity_y = 0.0;  // velocity: lattice velocity
  double velocity_max = 0.0;  // parabolic: peak inflow speed (lattice), along the inward normal
};

using SideSpecs = std::array<SideSpec, 4>;

class BoundaryConditions {
 public:
  /// Builds the ghost-fill list and Zou–He nodes for this rank's box. Throws core::InputError for
  /// inconsistent specs (one periodic side without its opposite, an empty segment, open sides meeting in a
  /// corner).
  BoundaryConditions(const parallel::Decomposition& decomposition, const LocalGrid& grid,
                     const SideSpecs& sides);

  /// Writes the ghost populations streaming in across walls and outflow sides into `planes`.
  template <class T>
  void fill(const PlanesOf<T>& planes) const {
    for (const Copy& c : copies_) planes[c.to_pop][c.to_cell] = planes[c.from_pop][c.from_cell];
  }
  /// The Zou-He nodes of this rank, in cell order (the kernels take them in their pass over the rows).
  const std::vector<ZouHeNode>& zou_he_nodes() const { return nodes_; }
  /// Scales the prescribed velocity of every velocity and parabolic node to `scale` times its input value
  /// (a start-up ramp). Not collective; cheap (the nodes of this rank only).
  void set_velocity_scale(double scale);
  /// Sets the density of every pressure node of `side` (a pressure schedule). Not collective; cheap.
  void set_side_density(Side side, double density);
  /// Cell type of owned cell (i, j), a CellType value (for output; cell_type_legend() says what each
  /// means).
  std::int32_t cell_type(std::int64_t i, std::int64_t j) const;

 private:
  struct Copy {
    int to_pop;
    std::ptrdiff_t to_cell;
    int from_pop;
    std::ptrdiff_t from_cell;
  };
  std::vector<Copy> copies_;
  std::vector<ZouHeNode> nodes_;
  std::vector<std::array<double, 2>> node_velocity_;  // input velocity of each node (scale 1)
  std::vector<std::int32_t> cell_types_;              // xm * ym
  std::int64_t xm_ = 0;
};

}  // namespace bplbm::lbm
