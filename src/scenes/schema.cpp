#include "bplbm/scenes/schema.hpp"

#include <limits>
#include <string>
#include <vector>

#include "bplbm/core/name_table.hpp"
#include "bplbm/coupling/coverage.hpp"
#include "bplbm/dem/bond_model.hpp"
#include "bplbm/dem/contact_model.hpp"
#include "bplbm/lbm/boundary.hpp"
#include "bplbm/lbm/collision.hpp"

namespace bplbm::scenes {
namespace {

using core::KeySpec;
using core::KeyType;
constexpr double kInf = std::numeric_limits<double>::infinity();

KeySpec integer(std::string name, std::string unit, std::string doc, std::string def, double min,
                double max) {
  KeySpec s{std::move(name), KeyType::kInteger, std::move(unit), std::move(doc), std::move(def)};
  s.min = min;
  s.max = max;
  return s;
}

KeySpec real(std::string name, std::string unit, std::string doc, std::string def, double min, double max,
             bool min_exclusive = false) {
  KeySpec s{std::move(name), KeyType::kReal, std::move(unit), std::move(doc), std::move(def)};
  s.min = min;
  s.max = max;
  s.min_exclusive = min_exclusive;
  return s;
}

KeySpec choice(std::string name, std::string doc, std::string def, std::vector<std::string> choices) {
  KeySpec s{std::move(name), KeyType::kString, "", std::move(doc), std::move(def)};
  s.choices = std::move(choices);
  return s;
}

KeySpec real_list(std::string name, std::string unit, std::string doc, double min = -kInf, double max = kInf,
                  bool min_exclusive = false) {
  KeySpec s{std::move(name), KeyType::kRealList, std::move(unit), std::move(doc), ""};
  s.min = min;
  s.max = max;
  s.min_exclusive = min_exclusive;
  return s;
}

/// {"none"} followed by `names` (a key whose "none" turns the model off).
std::vector<std::string> with_none(std::vector<std::string> names) {
  names.insert(names.begin(), "none");
  return names;
}

/// Keys every fluid scene needs (DEM scenes have no lattice, so the schema cannot mark them required).
KeySpec fluid_required(KeySpec k) {
  k.doc += " (required in fluid scenes)";
  return k;
}

/// [scene]: which kind of scene the file describes.
void add_scene_keys(core::Schema& s) {
  s.add(choice(
      "scene.type",
      "fluid: a lattice Boltzmann scene ([domain], [fluid], [boundary.*] ...); dem: particles only "
      "([particles], [contact], [bond], [dem], [walls]; no fluid keys); coupled: a fluid scene with "
      "moving particles ([particles], [contact], [bond], [dem] as in dem scenes, coupled both ways to "
      "the lattice; the DEM's walls lie on the four sides (or walls.box inside the domain) whatever their "
      "fluid type, which may be wall, pressure, velocity, parabolic or outflow but not periodic, with a gap "
      "at coupling.outlet; [preparation] may consolidate the sample first; no [obstacles], no walls.cavity)",
      "\"fluid\"", {"fluid", "dem", "coupled"}));
}

/// [domain]: the lattice.
void add_domain_keys(core::Schema& s) {
  s.add(fluid_required(integer("domain.nx", "cells",
                               "lattice cells along x (the physical size is kept: h = length_x / nx)", "", 2,
                               1e6)));
  s.add(fluid_required(integer("domain.ny", "cells",
                               "lattice cells along y; length_x / nx must equal length_y / ny", "", 2, 1e6)));
  s.add(fluid_required(
      real("domain.length_x", "m", "physical length of the domain along x", "", 0, kInf, true)));
  s.add(fluid_required(
      real("domain.length_y", "m", "physical length of the domain along y", "", 0, kInf, true)));
  s.add(choice("domain.balance",
               "how the lattice is cut over the ranks: cells (equal numbers of cells) or grains (coupled "
               "scenes: equal work as estimated from the grains at the start, a run of eight cells with a "
               "grain's edge costing domain.balance_edge_cost and one inside grains "
               "domain.balance_interior_cost fluid cells, the cuts those of the least largest box and the "
               "process grid the one that lowers it most, halo counted, unless -da_processors_x/y fix it; "
               "the start-up log gives the estimated imbalance of both). Either way the columns are cut at "
               "multiples of 8 (docs/model.md §9)",
               "\"cells\"", {"cells", "grains"}));
  s.add(
      real("domain.balance_edge_cost", "-",
           "grains: a cell in a run of eight with a grain's edge, in fluid cells' work (kernel-bench on the "
           "full wellbore's sample with water: 2.3-2.7)",
           "2.5", 0, 1000, true));
  s.add(
      real("domain.balance_interior_cost", "-",
           "grains: a cell in a run of eight wholly inside grains, in fluid cells' work (kernel-bench: 1.1)",
           "1.1", 0, 1000, true));
}

/// [fluid] and [time]: the fluid and its collision operator, the lattice time step.
void add_fluid_keys(core::Schema& s) {
  // [fluid]
  s.add(real("fluid.density", "kg/m^3", "reference fluid density rho_0", "1000.0", 0, kInf, true));
  s.add(fluid_required(real("fluid.viscosity", "m^2/s", "kinematic viscosity nu", "", 0, kInf, true)));
  s.add(choice("fluid.collision", "collision operator: " + core::describe(lbm::kCollisionOperators),
               "\"trt\"", core::names_of(lbm::kCollisionOperators)));
  s.add(
      real("fluid.tau", "-",
           "relaxation time (sets dt = (tau - 1/2) h^2 / (3 nu)); give exactly one of fluid.tau and time.dt",
           "", 0.5, 100.0, true));
  s.add(real("fluid.trt_magic", "-",
             "TRT/MRT magic parameter Lambda = (tau+ - 1/2)(tau- - 1/2); 3/16 puts walls exactly half-way, "
             "1/4 is the most stable",
             "0.1875", 0, 100.0, true));
  s.add(real("fluid.mrt_s_e", "-", "MRT relaxation rate of the energy moment e", "1.64", 0, 2, true));
  s.add(real("fluid.mrt_s_eps", "-", "MRT relaxation rate of the energy-square moment epsilon", "1.54", 0, 2,
             true));
  s.add(real(
      "fluid.mrt_s_q", "-",
      "MRT relaxation rate of the heat-flux moments q; default: from fluid.trt_magic as in TRT when that "
      "is given, else 1.2 (stable as tau -> 1/2, where the magic rule drives s_q to 0)",
      "", 0, 2, true));
  s.add(choice("fluid.les",
               "subgrid model (fluid.collision = \"rr\" only): " + core::describe(lbm::kSubgridModels),
               "\"none\"", core::names_of(lbm::kSubgridModels)));
  s.add(real("fluid.smagorinsky_constant", "-",
             "Smagorinsky constant C of fluid.les = \"smagorinsky\" (nu_t = (C h)^2 |S|); 0.1-0.2 is usual",
             "0.1", 0, 1.0, true));
  s.add(choice("fluid.precision",
               "precision of the stored populations: " + core::describe(lbm::kPrecisions) +
                   "; a restart keeps the checkpoint's",
               "\"double\"", core::names_of(lbm::kPrecisions)));
  s.add(real("fluid.bulk_rate", "-",
             "rr: relaxation rate of the trace of the stress (bulk viscosity cs^2 (1/rate - 1/2) lattice); "
             "default: the shear rate 1/tau, as BGK; 1 damps the sound that an under-resolved shear excites",
             "", 0, 2, true));
  s.add(real("fluid.acceleration_x", "m/s^2", "body acceleration (Guo forcing) along x", "0.0", -kInf, kInf));
  s.add(real("fluid.acceleration_y", "m/s^2", "body acceleration (Guo forcing) along y", "0.0", -kInf, kInf));

  // [time]
  s.add(real("time.dt", "s", "LBM time step (sets tau = 1/2 + 3 nu dt / h^2); alternative to fluid.tau", "",
             0, kInf, true));
}

/// [run] and [output]: when the run ends, checks and what is written.
void add_run_keys(core::Schema& s) {
  // [run]
  s.add(integer("run.steps", "steps",
                "the step at which the run ends, counted from t = 0 (also after a restart); alternative to "
                "run.end_time",
                "", 0, 1e12));
  s.add(real("run.end_time", "s", "physical end time; the run ends at the first step with t >= end_time", "",
             0, kInf));
  s.add(integer("run.check_interval", "steps", "steps between stability checks, progress and series rows",
                "100", 1, 1e9));
  s.add(real("run.max_lattice_velocity", "-", "stability guard: largest |u| in lattice units before exit 3",
             "0.3", 0, 1.0, true));
  s.add(real("run.progress_interval", "s", "wall-clock seconds between progress lines (0: every check)",
             "10.0", 0, kInf));
  s.add(real("run.wall_limit", "s",
             "wall clock after which the run stops at the next step boundary as on SIGTERM: checkpoint, "
             "fields, summary status interrupted, exit 5 (also --wall-limit); 0 = none",
             "0", 0, kInf));
  s.add(KeySpec{"run.timer_sync", KeyType::kBoolean, "",
                "profiling: an MPI_Barrier before every stage of the step, timed as stage sync, so that "
                "summary.json's time_<stage>_s is the stage's own work and communication and the wait for "
                "the slowest rank is time_sync_s (as LAMMPS's timer sync); costs the barriers",
                "false"});

  // [output]
  KeySpec dir{"output.dir", KeyType::kString, "", "output directory (created if missing)", ""};
  dir.required = true;
  s.add(dir);
  s.add(integer("output.interval", "steps", "steps between field outputs (HDF5 + XDMF); 0 = none", "0", 0,
                1e12));
  s.add(integer("output.checkpoint_interval", "steps",
                "steps between checkpoints OUTPUT_DIR/checkpoint-<step>.h5; 0 = none", "0", 0, 1e12));
  s.add(
      real("output.checkpoint_wall_interval", "s",
           "wall-clock seconds between checkpoints as well (taken at the next step where the ranks agree on "
           "stopping, about every 10^6 cell updates per rank); 0 = none",
           "0", 0, kInf));
  s.add(integer("output.checkpoint_keep", "",
                "newest checkpoints kept in output.dir (older ones are removed after each new one); 0 = all",
                "0", 0, 1e9));
  s.add(KeySpec{"output.final", KeyType::kBoolean, "", "write the fields of the final step", "true"});
  s.add(KeySpec{"output.overwrite", KeyType::kBoolean, "",
                "a run that starts at step 0 in an output.dir holding another run's results (series, "
                "fields, particles, checkpoints) removes them first; false: such a run is refused (exit 2). "
                "Also --overwrite",
                "false"});
}

/// [boundary.<side>] and the boundary schedules.
void add_boundary_keys(core::Schema& s) {
  for (const char* side : {"left", "right", "bottom", "top"}) {
    const std::string p = std::string("boundary.") + side + ".";
    s.add(fluid_required(
        choice(p + "type", "boundary type of this side", "", core::names_of(lbm::kSideTypes))));
    s.add(real(p + "pressure", "Pa", "pressure (gauge, relative to rho_0 c_s^2) of a pressure side", "",
               -kInf, kInf));
    s.add(real_list(p + "pressure_schedule", "Pa",
                    "pressure side: gauge pressures held one after the other, each for "
                    "boundary.schedule_interval (stage k from t = k interval; the last is kept to the end); "
                    "replaces pressure"));
    s.add(choice(p + "pressure_scheme", "pressure side: " + core::describe(lbm::kPressureSchemes, " or "),
                 "\"zou-he\"", core::names_of(lbm::kPressureSchemes)));
    s.add(real(p + "velocity_x", "m/s", "x velocity of a velocity side", "", -kInf, kInf));
    s.add(real(p + "velocity_y", "m/s", "y velocity of a velocity side", "", -kInf, kInf));
    s.add(real(p + "velocity_max", "m/s", "peak inflow speed of a parabolic side", "", -kInf, kInf));
    s.add(real(p + "from", "m",
               "start of the open segment along the side (x for bottom/top, y for left/right); "
               "the rest of the side is a wall",
               "", 0, kInf));
    s.add(real(p + "to", "m", "end of the open segment along the side", "", 0, kInf));
  }

  s.add(real("boundary.schedule_ramp", "s",
             "pressure schedules: each change (also the first stage, from gauge 0) is made linearly over "
             "this time from the stage's start instead of at once; a step change launches a pressure front "
             "that loads grains far more than the steady flow (0: at once)",
             "0.0", 0, kInf));
  s.add(real("boundary.schedule_interval", "s", "duration of each stage of the pressure schedules", "", 0,
             kInf, true));
  s.add(real(
      "boundary.ramp_time", "s",
      "velocity and parabolic sides start from rest and reach their velocity after this time, as "
      "(1 - cos(pi t / ramp_time)) / 2 (0: from the first step); a gentle start excites fewer sound waves",
      "0.0", 0, kInf));
}

/// [sponge]: an absorbing layer along one side.
void add_sponge_keys(core::Schema& s) {
  s.add(choice("sponge.side", "side along which an absorbing layer lies (none: no layer)", "\"none\"",
               {"none", "left", "right", "bottom", "top"}));
  s.add(real("sponge.length", "m", "width of the absorbing layer", "", 0, kInf, true));
  s.add(
      real("sponge.strength", "-",
           "relaxation towards the far-field equilibrium per step at the side; it grows as the square of the "
           "distance into the layer from 0 at its inner edge",
           "0.05", 0, 1, true));
  s.add(real("sponge.velocity_x", "m/s", "far-field x velocity the layer relaxes to", "", -kInf, kInf));
  s.add(real("sponge.velocity_y", "m/s", "far-field y velocity the layer relaxes to", "", -kInf, kInf));
  s.add(real("sponge.pressure", "Pa", "far-field gauge pressure the layer relaxes to", "0.0", -kInf, kInf));
}

/// [initial]: the initial state of the fluid.
void add_initial_keys(core::Schema& s) {
  s.add(choice("initial.type",
               "initial state: rest, uniform (velocity_x/y), taylor-green (vortex of "
               "amplitude velocity), pulse (Gaussian pressure pulse), poiseuille (plane "
               "Poiseuille profile along x of peak velocity between the bottom and top walls, with the "
               "pressure gradient 8 mu u0 / H^2 that drives it, anchored at the right (else left) pressure "
               "side; uniform pressure without one), double-shear-layer (two periodic shear layers "
               "u = velocity tanh(kappa (y/L - 1/4)) below y = L/2 and tanh(kappa (3/4 - y/L)) above, "
               "v = shear_perturbation velocity sin(2 pi (x/L + 1/4)); Minion & Brown 1997)",
               "\"rest\"", {"rest", "uniform", "taylor-green", "pulse", "poiseuille", "double-shear-layer"}));
  s.add(real("initial.velocity_x", "m/s", "uniform: initial x velocity", "", -kInf, kInf));
  s.add(real("initial.velocity_y", "m/s", "uniform: initial y velocity", "", -kInf, kInf));
  s.add(real("initial.velocity", "m/s",
             "taylor-green: velocity amplitude u_0; poiseuille: peak velocity; double-shear-layer: u_0", "",
             0, kInf, true));
  s.add(real("initial.shear_kappa", "-", "double-shear-layer: the layers' steepness kappa (80: thin layers)",
             "80.0", 0, kInf, true));
  s.add(real("initial.shear_perturbation", "-",
             "double-shear-layer: amplitude delta of the transverse perturbation, relative to u_0", "0.05", 0,
             kInf));
  s.add(real("initial.pressure", "Pa", "pulse: peak gauge pressure", "", -kInf, kInf));
  s.add(real("initial.radius", "m", "pulse: Gaussian radius", "", 0, kInf, true));
  s.add(real("initial.x", "m", "pulse: centre x", "", -kInf, kInf));
  s.add(real("initial.y", "m", "pulse: centre y", "", -kInf, kInf));
}

/// [obstacles]: fixed discs the fluid sees through partially saturated cells.
void add_obstacle_keys(core::Schema& s) {
  for (const char* key : {"x", "y", "radius"}) {
    KeySpec list{std::string("obstacles.") + key, KeyType::kRealList, "m",
                 std::string("fixed discs: ") +
                     (std::string(key) == "radius" ? "radii" : std::string(key) + " of the centres") +
                     " (lists of equal length)",
                 ""};
    list.min = std::string(key) == "radius" ? 0.0 : -kInf;
    list.min_exclusive = std::string(key) == "radius";
    s.add(list);
  }
  for (const char* key : {"velocity_x", "velocity_y", "angular_velocity"}) {
    const bool angular = std::string(key) == "angular_velocity";
    s.add(KeySpec{std::string("obstacles.") + key, KeyType::kRealList, angular ? "rad/s" : "m/s",
                  std::string("prescribed motion: constant ") + (angular ? "angular velocity" : key) +
                      " of each disc (a list as long as obstacles.radius; not given: 0)",
                  ""});
  }
  s.add(real(
      "obstacles.grow_time", "s",
      "the discs grow from nothing to their size over this time, as (1 - cos(pi t / grow_time)) / 2 of the "
      "radius (0: present from the start); a gentle start excites fewer sound waves",
      "0.0", 0, kInf));
  s.add(real("obstacles.hydraulic_radius_ratio", "-", "the fluid sees a disc of radius ratio * radius", "1.0",
             0, 1.0, true));
}

/// [coupling]: how the fluid sees solids.
void add_coupling_keys(core::Schema& s) {
  s.add(choice(
      "coupling.weighting",
      "solid weight B of a cell with solid fraction eps: " + core::describe(coupling::kWeightings, " or "),
      "\"linear\"", core::names_of(coupling::kWeightings)));
  s.add(real("coupling.hydraulic_radius_ratio", "-",
             "coupled scenes: the fluid sees each particle as a disc of radius ratio * radius (Wang et "
             "al. 2019: 0.85, so that packings leave pore channels open)",
             "1.0", 0, 1.0, true));

  s.add(real("coupling.cover_tolerance", "cells",
             "coupled scenes: a particle keeps the solid fractions of its cells while its centre has moved "
             "less than this (per axis) since they were computed (docs/model.md §5.6: no recomputation for "
             "grains at "
             "rest; the solid velocities are always current); 0: recomputed whenever it moves",
             "0.0", 0, 1.0));
  s.add(choice("coupling.interior",
               "coupled scenes: the cells deep inside a particle (the cell and its 8 neighbours wholly "
               "covered): " +
                   core::describe(coupling::kInteriorRules, " or "),
               "\"psm\"", core::names_of(coupling::kInteriorRules)));
  s.add(choice("coupling.outlet",
               "coupled scenes: a side whose open segment lets particles out (the well): the DEM wall of "
               "that side has a gap there, and a particle whose hydraulic disc comes within 1.5 cells of the "
               "segment is removed (counted by analysis wellbore as eroded); none: closed DEM walls",
               "\"none\"", {"none", "left", "right", "bottom", "top"}));
}

/// [analysis]: the result computed at the end.
void add_analysis_keys(core::Schema& s) {
  s.add(choice(
      "analysis.type",
      "result computed at the end: none; poiseuille (body-force channel, summary error_linf_rel); "
      "channel (pressure-driven, error_linf_rel); taylor-green (error_l2_rel); cylinder (obstacle 0: "
      "cd, cl, delta_p, recirculation_length); dem scenes: dem-collision (particles 0 and 1 collide once: "
      "restitution, damping_ratio, contact_time_s and their expected values), bond-tension (the bond "
      "0-1 pulled apart: peak_force_n, critical_bond_force_n, break_separation_m, delta2_m); coupled "
      "scenes: settling (particle 0: re_max = max rho_s |v| D / mu over every step, re_max_fluid_density "
      "= the same with rho_f, terminal_velocity_m_s = |v| there, time_re_max_s; the trajectory x, y, vx, "
      "vy, omega, re and fluid force in series.csv); wellbore (sand production, docs/model.md §7.4: "
      "erosion_ratio = "
      "mass of the particles whose centre entered analysis.cavity or that left through coupling.outlet "
      "/ initial formation mass, broken_bonds, first_break_time_s, fluid speed at analysis.probe_a and "
      "probe_b, pressure_difference_pa = left - right pressure); energy (doubly periodic flows: kinetic "
      "energy and enstrophy per unit mass, domain means, in series.csv and the summary, "
      "kinetic_energy_max_ratio = the largest E / E(0) at a check)",
      "\"none\"",
      {"none", "poiseuille", "channel", "taylor-green", "cylinder", "dem-collision", "bond-tension",
       "settling", "wellbore", "energy"}));
  s.add(real("analysis.reference_velocity", "m/s", "cylinder: velocity U in cd = 2 F_x / (rho U^2 D)", "", 0,
             kInf, true));
  s.add(real("analysis.probe_front_x", "m", "cylinder: front pressure probe x (delta_p = p_front - p_back)",
             "", -kInf, kInf));
  s.add(real("analysis.probe_front_y", "m", "cylinder: front pressure probe y", "", -kInf, kInf));
  s.add(real("analysis.probe_back_x", "m", "cylinder: back pressure probe x", "", -kInf, kInf));
  s.add(real("analysis.probe_back_y", "m", "cylinder: back pressure probe y", "", -kInf, kInf));
  s.add(real_list("analysis.cavity", "m",
                  "wellbore: [x, y, R] of the initial cavity: a particle whose centre enters it is eroded"));
  s.add(real_list("analysis.probe_a", "m", "wellbore: [x, y] of probe A (in the cavity, on the axis)"));
  s.add(real_list("analysis.probe_b", "m", "wellbore: [x, y] of probe B (at the cavity wall, on the axis)"));
}

/// [particles] of DEM and coupled scenes: where the discs come from.
void add_particle_keys(core::Schema& s) {
  s.add(choice(
      "particles.generator",
      "dem: where the discs come from: list (particles.x, y, radius ...) or hex-lattice (a jittered "
      "hexagonal lattice filling particles.region minus particles.hole, radii uniform in "
      "[radius_min, radius_max], overlaps relaxed over relax_steps; deterministic from particles.seed) or "
      "checkpoint (the particles of particles.file, a checkpoint of a DEM or coupled run: a prepared "
      "sample)",
      "", {"list", "hex-lattice", "checkpoint"}));
  {
    KeySpec file{
        "particles.file", KeyType::kString, "",
        "checkpoint: checkpoint-<step>.h5 of a DEM or coupled run (path as given, from the working "
        "directory). Its discs (ids, positions, velocities, spins, radii, kinematic flags), its intact "
        "bonds with their histories and its contact histories are taken over; masses follow "
        "particles.density; the run starts at t = 0 with no breaks recorded, and wall contacts start "
        "afresh (the walls are this scene's). Bonds: see particles.file_bonds",
        ""};
    s.add(file);
  }
  s.add(choice("particles.file_bonds",
               "checkpoint: keep (the file's intact bonds, with their histories; broken ones stay broken) or "
               "create (the file's bonds are dropped and pairs closer than bond.tolerance are bonded, as for "
               "the other generators: the bonding stage of a preparation). Without a bond law (bond.model = "
               "none) the file's bonds are dropped",
               "\"keep\"", {"keep", "create"}));
  s.add(real("particles.density", "kg/m^3",
             "dem: solid density rho_s of every disc (mass rho_s pi r^2 depth)", "", 0, kInf, true));
  s.add(real_list("particles.x", "m", "list: x of the disc centres (ids 0, 1, ... in list order)"));
  s.add(real_list("particles.y", "m", "list: y of the disc centres"));
  s.add(real_list("particles.radius", "m", "list: disc radii", 0, kInf, true));
  s.add(real_list("particles.velocity_x", "m/s", "list: initial x velocities (not given: 0)"));
  s.add(real_list("particles.velocity_y", "m/s", "list: initial y velocities (not given: 0)"));
  s.add(real_list("particles.angular_velocity", "rad/s",
                  "list: initial angular velocities, counter-clockwise (not given: 0)"));
  s.add(real_list("particles.fixed", "-",
                  "list: 1 = kinematic (moves with its initial velocity for ever, forces do not change it), "
                  "0 = free (not given: all free)",
                  0, 1));
  s.add(integer("particles.count", "-", "hex-lattice: number of discs", "", 1, 1e8));
  s.add(real("particles.radius_min", "m", "hex-lattice: smallest radius", "", 0, kInf, true));
  s.add(real("particles.radius_max", "m", "hex-lattice: largest radius (>= radius_min)", "", 0, kInf, true));
  s.add(real_list("particles.region", "m",
                  "hex-lattice: [x_min, y_min, x_max, y_max] of the filled rectangle"));
  s.add(real_list(
      "particles.hole", "m",
      "hex-lattice: [x, y, radius] of a circle left empty (e.g. the wellbore cavity); not given: none"));
  s.add(integer("particles.seed", "-",
                "hex-lattice: seed of the generator (SplitMix64); same seed, same sample", "1", 0, 9.2e18));
  s.add(integer(
      "particles.relax_steps", "steps",
      "hex-lattice: steps of overlap relaxation before bonding (dt of the run, frictionless, no gravity, "
      "velocities zeroed every step, dt = 0.25 of the critical step); then each disc shrinks by its largest "
      "residual overlap so that pressed pairs just touch (the bonds' rest state) and the sample starts "
      "free of stress",
      "2000", 0, 1e9));
}

/// [preparation]: consolidating a generated sample before the run.
void add_preparation_keys(core::Schema& s) {
  s.add(choice(
      "preparation.type",
      "hex-lattice: none, or consolidate (following Wang et al. 2019, §4: radius expansion to "
      "preparation.confining_stress with "
      "the cavity particles.hole held open by a circular constraint, walls fixed; then bonding (bond.*); "
      "the constraint shrinks to nothing over shrink_time; the sample settles over settle_time without "
      "it). The prepared sample is written to preparation.sample_file and the run starts from it at t = 0",
      "\"none\"", {"none", "consolidate"}));
  s.add(real("preparation.confining_stress", "Pa",
             "consolidate: target mean stress -(sigma_xx + sigma_yy) / 2 of the elastic contact forces over "
             "the sample's area (walls' box minus the half of the cavity inside it)",
             "", 0, kInf, true));
  s.add(real("preparation.damping", "N s/m",
             "consolidate: global damping -c v on every disc while the sample is prepared (dissipates "
             "the expansion's energy; the run itself uses dem.damping)",
             "", 0, kInf));
  s.add(real("preparation.consolidation_time", "s", "consolidate: duration of the radius expansion", "", 0,
             kInf, true));
  s.add(real("preparation.shrink_time", "s",
             "consolidate: the constraint's radius goes linearly from particles.hole's radius to 0 over this "
             "time, after bonding",
             "", 0, kInf));
  s.add(choice(
      "preparation.bond_after",
      "consolidate: when the bonds are made: consolidation (the order of Wang et al. 2019: bonded under "
      "stress, then the constraint is released) or settling (at the end, on the released sample). With the "
      "bonds of "
      "Wang et al. 2019 (F_bn / K_n^b = 0.25 um) nearly every bond made under stress breaks while "
      "the sample unloads; see docs/wellbore.md",
      "\"consolidation\"", {"consolidation", "settling"}));
  s.add(real("preparation.settle_time", "s", "consolidate: settling without the constraint at the end", "", 0,
             kInf));
  {
    KeySpec file{"preparation.sample_file", KeyType::kString, "",
                 "consolidate: HDF5 file the prepared sample is written to (group dem, as in a checkpoint: "
                 "start later runs from it with particles.generator = \"checkpoint\" and particles.file); "
                 "empty: OUTPUT_DIR/sample.h5",
                 "\"\""};
    s.add(file);
  }
}

/// [contact]: the contact law of unbonded pairs and walls.
void add_contact_keys(core::Schema& s) {
  s.add(choice(
      "contact.model",
      "dem: contact law of unbonded pairs and particle-wall contacts: " + core::describe(dem::kContactLaws),
      "", core::names_of(dem::kContactLaws)));
  s.add(real("contact.k_n", "N/m", "normal stiffness k_n (Wang et al. 2019: 5e7)", "", 0, kInf, true));
  s.add(real("contact.k_t", "N/m", "tangential stiffness k_t (Wang et al. 2019: 5e7)", "", 0, kInf));
  s.add(real("contact.damping_ratio", "-",
             "normal damping ratio xi: c_n = 2 xi sqrt(m* k_n) (Wang et al. 2019: 0.5)", "", 0, 0.999999));
  s.add(real("contact.friction", "-",
             "Coulomb friction coefficient mu: |F_t| <= mu F_n (Wang et al. 2019: 0.1)", "", 0, kInf));
  s.add(KeySpec{
      "contact.no_tension", KeyType::kBoolean, "",
      "false: the linear spring-dashpot oscillator, whose normal force may pull briefly at the end of a "
      "contact; restitution exp(-pi xi / sqrt(1 - xi^2)) and contact time pi / (omega_n sqrt(1 - "
      "xi^2)), omega_n = sqrt(k_n / m*), assume this. true: F_n clamped at >= 0, the contact ends "
      "when the force vanishes and the restitution is higher (about 0.30 instead of 0.16 at xi = 0.5; "
      "Schwager & Poeschel 2007)",
      "false"});
}

/// [bond]: the bond law of the cement.
void add_bond_keys(core::Schema& s) {
  s.add(choice("bond.model",
               "bond law of the cement: none (no bonds), or " + core::describe(dem::kBondLaws, ", or ") +
                   "; bonds are created at the start between pairs closer than r_a + r_b + bond.tolerance",
               "\"none\"", with_none(core::names_of(dem::kBondLaws))));
  s.add(real("bond.k_n", "N/m", "normal bond stiffness K_n^b (Wang et al. 2019: 2e7)", "", 0, kInf, true));
  s.add(real("bond.k_t", "N/m", "tangential bond stiffness K_t^b (Wang et al. 2019: 2e7)", "", 0, kInf));
  s.add(real("bond.tensile_strength", "N",
             "critical normal bond force F_bn (Wang et al. 2019: 5): delta_1 = -F_bn / K_n^b", "", 0, kInf,
             true));
  s.add(real(
      "bond.shear_strength", "N",
      "critical shear force F_bt: the bond breaks in shear when K_t^b |s| > F_bt + bond.shear_friction x "
      "max(0, F_n^b) (the mu F_n^b of Wang et al. 2019 alone is ill-defined in tension); not given: F_bn",
      "", 0, kInf, true));
  s.add(real("bond.shear_friction", "-",
             "mu_b: a compressed bond's shear strength grows by mu_b times its elastic normal force (the "
             "cap mu F_n^b of Wang et al. 2019, eq. 7, in compression); 0: the shear strength is F_bt alone",
             "0.0", 0, kInf));
  s.add(real("bond.softening_ratio", "-",
             "delta_2 / delta_1: the bond softens linearly from delta_1 and breaks at "
             "delta_2 (1: brittle)",
             "2.0", 1.0, kInf));
  s.add(real("bond.damping_ratio", "-", "normal bond dashpot 2 xi sqrt(m* K_n^b) (Wang et al. 2019: 0.5)", "",
             0, kInf));
  s.add(choice(
      "bond.rest_state",
      "touching: a bond carries no force when its pair just touches (as in Wang et al. 2019; a pair "
      "bonded across a gap wider than |delta_2| = softening_ratio F_bn / K_n^b breaks at once); initial: "
      "when the pair is as it was at bond creation (LAMMPS BPM's choice; a generated sample starts free of "
      "stress)",
      "\"touching\"", {"touching", "initial"}));
  s.add(real("bond.tolerance", "m",
             "bond every pair whose gap |x_b - x_a| - r_a - r_b is below this at the start", "", 0, kInf));
}

/// [dem] and [walls]: the DEM time step, damping, gravity and walls.
void add_dem_keys(core::Schema& s) {
  // [dem]
  s.add(real("dem.depth", "m", "disc thickness: masses are rho_s pi r^2 depth, forces per this depth", "1.0",
             0, kInf, true));
  s.add(
      real("dem.dt", "s",
           "DEM time step; not given: dem.time_step_safety x the critical step (coupled scenes: the largest "
           "dt_lbm / n_sub, n_sub a whole number of sub-steps per lattice step, that does not exceed it)",
           "", 0, kInf, true));
  s.add(real("dem.time_step_safety", "-",
             "dt = safety x 2 sqrt(m_min / k_max), k_max over the contact and bond stiffnesses "
             "(0.1-0.2; above 0.2 the start-up warns; docs/model.md §6.9)",
             "0.1", 0, 1, true));
  s.add(real("dem.damping", "N s/m", "global (background) damping c: force -c v on every free disc", "0.0", 0,
             kInf));
  s.add(real("dem.rotational_damping", "N m s", "global rotational damping: torque -c_rot omega", "0.0", 0,
             kInf));
  s.add(real(
      "dem.gravity_x", "m/s^2",
      "gravity g along x (dem scenes: no buoyancy; coupled scenes: the discs feel (1 - rho_f / rho_s) g, "
      "as the lattice carries no hydrostatic gradient)",
      "0.0", -kInf, kInf));
  s.add(real("dem.gravity_y", "m/s^2", "gravity g along y (e.g. -9.81; buoyancy as dem.gravity_x)", "0.0",
             -kInf, kInf));
  s.add(
      real("dem.skin_ratio", "-",
           "Verlet-list skin as a fraction of the smallest radius (the list is rebuilt when a disc has moved "
           "half of it)",
           "0.2", 0, 10, true));
  s.add(real("dem.max_overlap", "-",
             "stability guard: largest overlap / smaller radius before exit 3 (docs/model.md §8)", "0.3", 0,
             1, true));
  s.add(choice(
      "dem.parallel",
      "replicated (every rank integrates every grain) or decomposed (the rank whose box holds a grain's "
      "centre owns it, with ghosts; in coupled scenes the boxes are the lattice's; bitwise the same "
      "particles on any rank count; docs/model.md §9; coupled: analysis none or wellbore)",
      "\"replicated\"", {"replicated", "decomposed"}));

  // [walls]
  s.add(real_list("walls.box", "m",
                  "[x_min, y_min, x_max, y_max]: four rigid one-sided walls at rest around the particles "
                  "(contact law as particle pairs, m* = m); dem scenes, not given: no walls; coupled scenes, "
                  "not given: the domain's sides (a box inside the domain keeps grains off open segments)"));
  s.add(real_list("walls.cavity", "m",
                  "dem: [x, y, R]: a circular wall that keeps the discs outside it (the wellbore cavity's "
                  "constraint while a sample is prepared); not given: none"));
  s.add(
      real_list("walls.cavity_shrink", "s",
                "dem: [t_start, t_end]: the cavity wall's radius shrinks linearly from R to 0 between these "
                "times (the dashpot sees the moving surface), and the wall is gone from t_end on; not given: "
                "it stays"));
}

/// Every key, section by section; the order is that of inputs/README.md. Physics without a safe default has
/// none: a scene that needs it and does not give it is rejected.
core::Schema build() {
  core::Schema s;
  add_scene_keys(s);
  add_domain_keys(s);
  add_fluid_keys(s);
  add_run_keys(s);
  add_boundary_keys(s);
  add_sponge_keys(s);
  add_initial_keys(s);
  add_obstacle_keys(s);
  add_coupling_keys(s);
  add_analysis_keys(s);
  add_particle_keys(s);
  add_preparation_keys(s);
  add_contact_keys(s);
  add_bond_keys(s);
  add_dem_keys(s);
  return s;
}

}  // namespace

const core::Schema& input_schema() {
  static const core::Schema schema = build();
  return schema;
}

}  // namespace bplbm::scenes
