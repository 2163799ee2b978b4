#include "bplbm/run/time_step.hpp"

namespace bplbm::run {

std::vector<Stage> time_step(const StepPieces& p) {
  using Kind = Stage::Kind;
  std::vector<Stage> step;
  auto add = [&](Stage s) {
    if (s) step.push_back(std::move(s));
  };
  lbm::Fluid* fluid = p.fluid;
  coupling::ParticleCoupling* coupling = p.coupling;
  dem::DemSystem* dem = p.dem;

  // Before the lattice step: solids where they are now, boundary values for this step.
  add(p.obstacles);
  if (coupling)
    add({"coupling_cover", Kind::kCompute, [=](std::int64_t n, double) { coupling->cover_checked(n); }});
  add({"pressure_schedule", Kind::kOther, p.pressure_schedule});
  add({"boundary_ramp", Kind::kOther, p.boundary_ramp});
  // The lattice step: halo, boundary ghosts, fused stream-collide (Zou-He nodes included).
  if (fluid) {
    add({"halo", Kind::kExchange, [=](std::int64_t, double) { fluid->exchange_halo(); }});
    add({"boundary", Kind::kCompute, [=](std::int64_t, double) { fluid->fill_boundaries(); }});
    add({"collide_stream", Kind::kCompute, [=](std::int64_t, double) { fluid->stream_collide(); }});
  }
  // After it: the fluid's forces move the grains (DEM sub-steps), or the DEM alone advances.
  if (coupling) {
    add({"coupling_dem", Kind::kExchange,
         [=](std::int64_t n, double) { coupling->exchange_and_advance(n); }});
  }
  if (dem) {
    const double dt = p.dem_dt;
    const std::function<void(dem::DemSystem&)> control = p.dem_control;
    add({"dem", Kind::kCompute, [=](std::int64_t, double) {
           if (control) control(*dem);
           dem->step(dt);
         }});
  }
  add({"particle_outlet", Kind::kOther, p.outlet});
  add(p.track);
  return step;
}

}  // namespace bplbm::run
