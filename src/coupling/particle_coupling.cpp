#include "bplbm/coupling/particle_coupling.hpp"

#include <mpi.h>

#include <cmath>
#include <stdexcept>

#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"

namespace bplbm::coupling {
namespace {

// The discs as the fluid sees them (lattice units, hydraulic radius), into `out`.
void lattice_discs(const dem::ParticleStore& p, const core::Units& u, double ratio,
                   std::vector<SolidDisc>& out) {
  out.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    out[i] = {{p.x[i] / u.h, p.y[i] / u.h, ratio * p.radius[i] / u.h},
              u.velocity_to_lattice(p.vx[i]),
              u.velocity_to_lattice(p.vy[i]),
              p.omega[i] * u.dt};
  }
}

}  // namespace

ParticleCoupling::ParticleCoupling(lbm::Fluid& fluid, dem::DemSystem& system, const core::Units& units,
                                   const ParticleCouplingParams& params)
    : fluid_(fluid),
      system_(system),
      units_(units),
      params_(params),
      dt_dem_(units.dt / params.substeps),
      coverage_(system.particles().size(), fluid.decomposition().box(), fluid.grid(), params.weighting,
                params.tau, params.cover_tolerance, params.interior_equilibrium, field_),
      forces_si_(system.particles().size()) {
  if (params.substeps < 1) throw std::invalid_argument("ParticleCoupling: substeps must be >= 1");
  int open = fluid.boundaries().zou_he_nodes().empty() ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &open, 1, MPI_INT, MPI_MAX, fluid.decomposition().comm());
  open_sides_ = open != 0;
  fluid_.set_solid_field(&field_);
  cover();
}

ParticleCoupling::~ParticleCoupling() { fluid_.set_solid_field(nullptr); }

void ParticleCoupling::particles_changed() {
  update_discs();
  coverage_ = FieldCoverage(discs_.size(), fluid_.decomposition().box(), fluid_.grid(), params_.weighting,
                            params_.tau, params_.cover_tolerance, params_.interior_equilibrium, field_);
  if (!restored_.empty()) {
    coverage_.restore_cache(restored_, field_);
    restored_.clear();
  }
  forces_si_.assign(discs_.size(), SolidForce{});
}

void ParticleCoupling::update_discs() {
  lattice_discs(system_.particles(), units_, params_.hydraulic_radius_ratio, discs_);
}

void ParticleCoupling::cover() {
  update_discs();
  coverage_.update(discs_, field_, shared_);
  if (fluid_.field_covers_node())
    throw std::invalid_argument("ParticleCoupling: a disc covers a pressure or velocity node");
  std::vector<lbm::SolidCell> cells = fluid_.take_solid_cells();  // reuse the storage
  cells.swap(shared_);
  fluid_.set_solid_cells(std::move(cells));
}

void ParticleCoupling::cover_checked(std::int64_t step) {
  int bad = 0;
  try {
    cover();
  } catch (const std::invalid_argument&) {
    bad = 1;
  }
  // Only scenes with pressure or velocity nodes can fail here: walls-only scenes skip the reduction.
  if (!open_sides_) return;
  MPI_Allreduce(MPI_IN_PLACE, &bad, 1, MPI_INT, MPI_MAX, fluid_.decomposition().comm());
  if (bad) {
    throw core::Error(
        core::ExitCode::kOther,
        core::format("step %lld: a particle covers a cell of a pressure or velocity boundary (the "
                     "grains must stay off the open segments; a smaller "
                     "coupling.hydraulic_radius_ratio leaves a gap at the DEM walls)",
                     static_cast<long long>(step)));
  }
}

void ParticleCoupling::exchange_and_advance(std::int64_t step) {
  const auto& dec = fluid_.decomposition();
  // The cells still carry the momentum transfer of the step just done, with the discs of cover().
  const std::vector<SolidForce> f =
      solid_forces(field_, fluid_.solid_cells(), discs_, dec.box(), fluid_.grid(), dec.comm());
  dem::ParticleStore& p = system_.particles();
  const double depth = p.depth();
  for (std::size_t i = 0; i < p.size(); ++i) {
    // Lattice force per unit depth -> N per metre -> N on the disc; torque has one more length h.
    forces_si_[i] = {units_.force_per_depth_to_si(f[i].fx) * depth,
                     units_.force_per_depth_to_si(f[i].fy) * depth,
                     units_.force_per_depth_to_si(f[i].torque) * units_.h * depth};
    p.fx_ext[i] = forces_si_[i].fx;
    p.fy_ext[i] = forces_si_[i].fy;
    p.torque_ext[i] = forces_si_[i].torque;
    if (!std::isfinite(forces_si_[i].fx) || !std::isfinite(forces_si_[i].fy) ||
        !std::isfinite(forces_si_[i].torque)) {
      throw core::Error(
          core::ExitCode::kUnstable,
          core::format("numerical instability at step %lld: the fluid force on particle %lld is "
                       "not finite (the fluid around it has become unstable)",
                       static_cast<long long>(step), static_cast<long long>(p.id[i])));
    }
  }
  for (int s = 0; s < params_.substeps; ++s) system_.step(dt_dem_);
  if (const std::int64_t bad = system_.first_nonfinite_particle(); bad >= 0) {
    throw core::Error(core::ExitCode::kUnstable,
                      core::format("numerical instability at step %lld: particle %lld has a non-finite state",
                                   static_cast<long long>(step), static_cast<long long>(bad)));
  }
  const dem::DemSystem::Overlap o = system_.worst_overlap();
  if (o.ratio > params_.max_overlap_ratio) {
    const std::string what =
        o.id_b >= 0 ? core::format("particles %lld and %lld", static_cast<long long>(o.id_a),
                                   static_cast<long long>(o.id_b))
                    : core::format("particle %lld and wall %d", static_cast<long long>(o.id_a), o.wall);
    throw core::Error(
        core::ExitCode::kUnstable,
        core::format("numerical instability at step %lld: an overlap reaches %.3g of the smaller "
                     "radius (%s at %.4g, %.4g m; limit dem.max_overlap = %.3g; a smaller DEM time step or "
                     "softer contacts)",
                     static_cast<long long>(step), o.ratio, what.c_str(), o.x, o.y,
                     params_.max_overlap_ratio));
  }
}

}  // namespace bplbm::coupling
