#include "bplbm/coupling/particle_coupling.hpp"

#include <mpi.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_set>

#include "bplbm/core/agree.hpp"
#include "bplbm/core/error.hpp"
#include "bplbm/core/log.hpp"

namespace bplbm::coupling {

ParticleCoupling::ParticleCoupling(lbm::Fluid& fluid, dem::DemSystem& system, const core::Units& units,
                                   const ParticleCouplingParams& params,
                                   std::shared_ptr<dem::ParticleExchange> exchange)
    : fluid_(fluid),
      system_(system),
      units_(units),
      params_(params),
      exchange_(std::move(exchange)),
      dt_dem_(units.dt / params.substeps),
      coverage_(0, fluid.decomposition().box(), fluid.grid(), params.weighting, params.tau,
                params.cover_tolerance, params.interior_equilibrium, field_) {
  if (params.substeps < 1) throw std::invalid_argument("ParticleCoupling: substeps must be >= 1");
  int open = fluid.boundaries().zou_he_nodes().empty() ? 0 : 1;
  MPI_Allreduce(MPI_IN_PLACE, &open, 1, MPI_INT, MPI_MAX, fluid.decomposition().comm());
  open_sides_ = open != 0;
  fluid_.set_solid_field(&field_);
  assign_slots(false);
  cover();
}

ParticleCoupling::~ParticleCoupling() { fluid_.set_solid_field(nullptr); }

void ParticleCoupling::assign_slots(bool forward) {
  const dem::ParticleStore& p = system_.particles();
  const std::size_t n = p.size();
  // Free the slots of particles no longer held.
  std::unordered_set<std::int64_t> held(p.id.begin(), p.id.end());
  for (std::size_t s = 0; s < id_of_slot_.size(); ++s) {
    const std::int64_t id = id_of_slot_[s];
    if (id < 0 || held.count(id) != 0) continue;
    coverage_.vacate(s);
    discs_[s].disc.r = -1.0;
    slot_by_id_.erase(id);
    id_of_slot_[s] = -1;
    free_slots_.push_back(static_cast<std::int32_t>(s));
  }
  // Every held particle's slot; the new ones' are taken from the free list, or added.
  slot_of_.assign(n, -1);
  std::vector<std::size_t> arrived;
  for (std::size_t i = 0; i < n; ++i) {
    const auto it = slot_by_id_.find(p.id[i]);
    if (it != slot_by_id_.end()) {
      slot_of_[i] = it->second;
      continue;
    }
    std::int32_t s;
    if (!free_slots_.empty()) {
      s = free_slots_.back();
      free_slots_.pop_back();
    } else {
      s = static_cast<std::int32_t>(id_of_slot_.size());
      id_of_slot_.push_back(-1);
      discs_.push_back(SolidDisc{{0.0, 0.0, -1.0}, 0.0, 0.0, 0.0, -1});
      coverage_.resize(id_of_slot_.size(), field_);
    }
    id_of_slot_[static_cast<std::size_t>(s)] = p.id[i];
    slot_by_id_.emplace(p.id[i], s);
    slot_of_[i] = s;
    arrived.push_back(i);
  }
  // A ghost that arrived takes the place where its owner last computed its fractions.
  if (forward && exchange_) {
    local_.assign(3 * n, -1.0);
    for (std::size_t i = 0; i < n; ++i) {
      const Disc a = coverage_.anchor(static_cast<std::size_t>(slot_of_[i]));
      local_[3 * i] = a.x;
      local_[3 * i + 1] = a.y;
      local_[3 * i + 2] = a.r;
    }
    exchange_->forward(local_, 3);
    for (const std::size_t i : arrived) {
      if (!p.is_ghost(i)) continue;  // an owned newcomer was a ghost here before (within the reach)
      coverage_.place(static_cast<std::size_t>(slot_of_[i]), local_[3 * i], local_[3 * i + 1],
                      local_[3 * i + 2]);
    }
  }
  layout_ = p.layout_version();
  if (exchange_) epoch_ = exchange_->epoch();
  forces_si_.assign(n, SolidForce{});
}

void ParticleCoupling::particles_changed() {
  if (!restored_.empty()) {
    // A restart: every disc's fractions where the checkpoint says, in a coverage built anew.
    coverage_ = FieldCoverage(0, fluid_.decomposition().box(), fluid_.grid(), params_.weighting, params_.tau,
                              params_.cover_tolerance, params_.interior_equilibrium, field_);
    slot_of_.clear();
    id_of_slot_.clear();
    free_slots_.clear();
    slot_by_id_.clear();
    discs_.clear();
    assign_slots(false);
    const dem::ParticleStore& p = system_.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto it = restored_.find(p.id[i]);
      if (it == restored_.end()) continue;  // not yet computed when the checkpoint was written
      coverage_.place(static_cast<std::size_t>(slot_of_[i]), it->second[0], it->second[1], it->second[2]);
    }
    restored_.clear();
    return;
  }
  assign_slots(true);
}

std::vector<double> ParticleCoupling::coverage_positions() const {
  std::vector<double> xyr;
  xyr.reserve(3 * slot_of_.size());
  for (const std::int32_t s : slot_of_) {
    const Disc a = coverage_.anchor(static_cast<std::size_t>(s));
    xyr.push_back(a.x);
    xyr.push_back(a.y);
    xyr.push_back(a.r);
  }
  return xyr;
}

void ParticleCoupling::restore_coverage(const std::vector<std::int64_t>& ids,
                                        const std::vector<double>& xyr) {
  if (xyr.size() != 3 * ids.size())
    throw std::invalid_argument("the coverage positions are not three per particle");
  restored_.clear();
  for (std::size_t k = 0; k < ids.size(); ++k)
    restored_[ids[k]] = {xyr[3 * k], xyr[3 * k + 1], xyr[3 * k + 2]};
}

void ParticleCoupling::update_discs() {
  const dem::ParticleStore& p = system_.particles();
  const core::Units& u = units_;
  const double ratio = params_.hydraulic_radius_ratio;
  for (std::size_t i = 0; i < p.size(); ++i) {
    discs_[static_cast<std::size_t>(slot_of_[i])] = {{p.x[i] / u.h, p.y[i] / u.h, ratio * p.radius[i] / u.h},
                                                     u.velocity_to_lattice(p.vx[i]),
                                                     u.velocity_to_lattice(p.vy[i]),
                                                     p.omega[i] * u.dt,
                                                     p.id[i]};
  }
}

void ParticleCoupling::cover() {
  // Particles added or removed by hand in a replicated run (a decomposed one changes at collective points).
  if (system_.particles().layout_version() != layout_ && !exchange_) assign_slots(false);
  if (exchange_) exchange_->finish_refresh();  // the ghosts' velocities of the last step's end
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

void ParticleCoupling::agree_unstable(const std::string& message) const {
  // Replicated: every rank has found the same.
  const std::string first = exchange_ ? core::first_error(fluid_.decomposition().comm(), message) : message;
  if (!first.empty()) throw core::UnstableError(first);
}

void ParticleCoupling::exchange_and_advance(std::int64_t step) {
  const auto& dec = fluid_.decomposition();
  // The cells still carry the momentum transfer of the step just done, with the discs of cover(): this
  // rank's part per slot, then per held particle, summed on the owners (exact in any order).
  local_solid_forces(field_, fluid_.solid_cells(), discs_, dec.box(), fluid_.grid(), sums_);
  dem::ParticleStore& p = system_.particles();
  const std::size_t n = p.size();
  local_.resize(3 * n);
  auto take = [&](bool ghosts) {
    for (std::size_t i = 0; i < n; ++i) {
      if (p.is_ghost(i) != ghosts) continue;
      for (std::size_t c = 0; c < 3; ++c)
        local_[3 * i + c] = sums_[3 * static_cast<std::size_t>(slot_of_[i]) + c];
    }
  };
  if (exchange_) {
    take(true);  // the ghosts' parts travel to their owners while the owned particles' are taken
    exchange_->reverse_sum(local_, 3, [&] { take(false); });
  } else {
    take(false);  // replicated: every particle held is owned
    MPI_Allreduce(MPI_IN_PLACE, local_.data(), static_cast<int>(local_.size()), MPI_DOUBLE, MPI_SUM,
                  dec.comm());
  }
  const double depth = p.depth();
  std::string error;
  for (std::size_t i = 0; i < n; ++i) {
    // Lattice force per unit depth -> N per metre -> N on the disc; torque has one more length h.
    forces_si_[i] = {units_.force_per_depth_to_si(local_[3 * i]) * depth,
                     units_.force_per_depth_to_si(local_[3 * i + 1]) * depth,
                     units_.force_per_depth_to_si(local_[3 * i + 2]) * units_.h * depth};
    if (p.is_ghost(i)) continue;
    p.fx_ext[i] = forces_si_[i].fx;
    p.fy_ext[i] = forces_si_[i].fy;
    p.torque_ext[i] = forces_si_[i].torque;
    if (error.empty() && (!std::isfinite(forces_si_[i].fx) || !std::isfinite(forces_si_[i].fy) ||
                          !std::isfinite(forces_si_[i].torque))) {
      error = core::format(
          "numerical instability at step %lld: the fluid force on particle %lld is not finite (the fluid "
          "around it has become unstable)",
          static_cast<long long>(step), static_cast<long long>(p.id[i]));
    }
  }
  if (exchange_) {
    // Agreed in the first sub-step's exchange, before any particle leaves its box: a non-finite force
    // only makes the drift's positions non-finite, and the step stops there on every rank.
    if (!error.empty()) exchange_->raise_at_next_update(std::move(error));
    error.clear();
  } else {
    agree_unstable(error);
  }
  for (int s = 0; s < params_.substeps; ++s) system_.step(dt_dem_);
  std::int64_t bad = -1;
  dem::DemSystem::Overlap o;
  auto checks = [&] {
    bad = system_.first_nonfinite_particle();
    o = system_.force_overlap();  // the step's end: its last force evaluation was made there
  };
  if (exchange_) {
    // The ghosts' velocities of the step's end, for the next cover(), which takes them: the messages travel
    // while the checks, the outputs and the analysis run. The ghosts' positions are already the step's,
    // and their velocities are checked by their owners.
    exchange_->start_refresh(system_);
    checks();
    if (exchange_->epoch() != epoch_) assign_slots(true);
  } else {
    checks();
  }
  if (bad >= 0) {
    error = core::format("numerical instability at step %lld: particle %lld has a non-finite state",
                         static_cast<long long>(step), static_cast<long long>(bad));
  }
  if (error.empty() && o.ratio > params_.max_overlap_ratio) {
    const std::string what =
        o.id_b >= 0 ? core::format("particles %lld and %lld", static_cast<long long>(o.id_a),
                                   static_cast<long long>(o.id_b))
                    : core::format("particle %lld and wall %d", static_cast<long long>(o.id_a), o.wall);
    error = core::format(
        "numerical instability at step %lld: an overlap reaches %.3g of the smaller radius (%s at %.4g, "
        "%.4g m; limit dem.max_overlap = %.3g; a smaller DEM time step or softer contacts)",
        static_cast<long long>(step), o.ratio, what.c_str(), o.x, o.y, params_.max_overlap_ratio);
  }
  if (defer_agreement_) {
    step_error_ = std::move(error);
    return;
  }
  agree_unstable(error);
}

}  // namespace bplbm::coupling
