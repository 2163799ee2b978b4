// The lattice Boltzmann fluid of one rank: populations, halo, boundaries and the collision model.
// A time step is the three stages exchange_halo() -> fill_boundaries() -> stream_collide(), which the run
// module calls and times separately.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "bplbm/lbm/boundary.hpp"
#include "bplbm/lbm/collision.hpp"
#include "bplbm/lbm/halo.hpp"
#include "bplbm/lbm/populations.hpp"
#include "bplbm/lbm/solid_cells.hpp"
#include "bplbm/lbm/solid_field.hpp"
#include "bplbm/parallel/decomposition.hpp"

namespace bplbm::lbm {

using CollisionModel = std::variant<Bgk, Trt, Mrt, Rr>;

/// Fluid parameters in lattice units.
struct FluidParams {
  CollisionModel collision = Bgk{1.0};
  double force_x = 0.0, force_y = 0.0;       // body force per cell (lattice units), Guo forcing
  Precision precision = Precision::kDouble;  // of the stored populations and the bulk kernel's arithmetic
};

/// Macroscopic state of one cell, lattice units.
struct Moments {
  double rho, ux, uy;
};

/// An absorbing (sponge) layer: after the collision, each of its cells relaxes towards the equilibrium of
/// a far-field state, f_i <- f_i - strength (f_i - f_i^eq(rho, u)), which damps the sound waves and wake
/// disturbances that the open boundaries would reflect (lattice units).
struct Sponge {
  double rho = 1.0, ux = 0.0, uy = 0.0;
  struct Cell {
    std::ptrdiff_t cell;  // plane offset
    double strength;      // in (0, 1]
  };
  std::vector<Cell> cells;
};

/// Reductions over the owned cells, used by the stability guard and the progress line.
struct FieldStats {
  double mass_deviation = 0.0;  // sum of (rho - 1): the mass is cells + this
  double max_speed = 0.0;       // max |u|
  std::int64_t bad_cell = -1;   // first (lowest global index) cell with NaN/Inf, rho <= 0 or |u| > limit
  double bad_rho = 0.0, bad_speed = 0.0;
};

class Fluid {
 public:
  /// Collective. Allocates the populations of the owned box plus halo and sets up exchange and boundaries.
  Fluid(const parallel::Decomposition& decomposition, const FluidParams& params, const SideSpecs& sides);

  /// Sets the pre-collision populations from a state given per global cell (i, j): equilibrium plus the
  /// optional non-equilibrium part, then collides once so that the time loop starts from a post-collision
  /// state. `state` returns rho, ux, uy; `non_equilibrium` (may be empty) adds f_neq_k.
  void initialise(
      const std::function<Moments(std::int64_t, std::int64_t)>& state,
      const std::function<void(std::int64_t, std::int64_t, const Moments&, double*)>& non_equilibrium);

  void exchange_halo() {
    std::visit([&](auto& p) { halo_.exchange(p.current()); }, populations_);
  }
  void fill_boundaries() {
    std::visit([&](auto& p) { boundaries_.fill(p.current()); }, populations_);
  }
  /// Bulk stream-collide over the owned box, then the Zou–He nodes, then the cells covered by solids
  /// (partially saturated cells), then swaps the buffers.
  void stream_collide();

  /// Replaces the list of owned cells covered by solids (weights, solid velocities). A cell may not be a
  /// Zou–He node as well (std::invalid_argument). After each stream_collide() every slot holds the momentum
  /// it received in that step.
  void set_solid_cells(std::vector<SolidCell> cells);
  /// Hands the covered cells back (leaving none), so that their storage can be refilled and set again.
  std::vector<SolidCell> take_solid_cells() { return std::move(solid_cells_); }
  const std::vector<SolidCell>& solid_cells() const { return solid_cells_; }
  /// Uses `field` (not owned; nullptr: none) in the bulk stream-collide for the cells of one solid; its
  /// per-cell arrays must have grid().plane entries (std::invalid_argument). The SolidCell list still
  /// applies after it (cells of several solids, fixed obstacles).
  void set_solid_field(SolidField* field);
  const SolidField* solid_field() const { return solid_field_; }
  /// Whether the field covers a Zou-He node (a scene error). Not collective.
  bool field_covers_node() const;
  /// The field's weight B of owned cell (i, j): 0 outside solids, 1 in deep interiors. Listed cells are
  /// not included (see solid_cells()).
  double solid_weight(std::int64_t i, std::int64_t j) const;
  /// Replaces the sponge layer of this rank's owned cells (applied last in stream_collide()).
  void set_sponge(Sponge sponge) { sponge_ = std::move(sponge); }

  /// Moments of owned cell (i, j) (local indices) of the current state.
  Moments moments(std::int64_t i, std::int64_t j) const;
  /// Whether the collision carries a subgrid model (an eddy viscosity to report).
  bool has_subgrid_model() const;
  /// The subgrid model's eddy viscosity (lattice units) at owned cell (i, j) of the current state
  /// (Rr::eddy_viscosity); 0 without a subgrid model.
  double eddy_viscosity(std::int64_t i, std::int64_t j) const;
  /// Stats over the owned cells (local, not reduced). `speed_limit` marks cells above it as bad.
  FieldStats stats(double speed_limit) const;

  const LocalGrid& grid() const {
    return std::visit([](const auto& p) -> const LocalGrid& { return p.grid(); }, populations_);
  }
  /// Calls f(planes) with the current (post-collision) state's planes, a PlanesOf<double> or
  /// PlanesOf<float> by the precision (checkpoints write and restore them).
  template <class F>
  void visit_current(F&& f) {
    std::visit([&](auto& p) { f(p.current()); }, populations_);
  }
  const BoundaryConditions& boundaries() const { return boundaries_; }
  /// Scales the velocity of the velocity and parabolic boundaries (see BoundaryConditions). Not collective.
  void set_inflow_scale(double scale) { boundaries_.set_velocity_scale(scale); }
  /// The lattice density of the pressure nodes of `side` (a pressure schedule). Not collective.
  void set_side_density(Side side, double density) { boundaries_.set_side_density(side, density); }
  const FluidParams& params() const { return params_; }
  const parallel::Decomposition& decomposition() const { return decomposition_; }
  std::size_t halo_bytes() const { return halo_.bytes_per_exchange(); }

 private:
  template <class T>
  void initialise_planes(const PlanesOf<T>& p,
                         const std::function<Moments(std::int64_t, std::int64_t)>& state,
                         const std::function<void(std::int64_t, std::int64_t, const Moments&, double*)>& neq);
  template <class T>
  void stream_collide_planes(PopulationsOf<T>& populations);

  const parallel::Decomposition& decomposition_;
  FluidParams params_;
  using AnyPopulations = std::variant<PopulationsOf<double>, PopulationsOf<float>>;
  static AnyPopulations make_populations(Precision precision, const LocalGrid& grid);
  AnyPopulations populations_;
  PopulationHalo halo_;
  BoundaryConditions boundaries_;
  std::vector<SolidCell> solid_cells_;
  SolidField* solid_field_ = nullptr;
  Sponge sponge_;
  bool forced_ = false;
};

/// Name of a collision model ("bgk", "trt", "mrt", "rr").
const char* collision_name(const CollisionModel& model);

}  // namespace bplbm::lbm
