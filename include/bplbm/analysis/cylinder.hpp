// The cylinder analysis (docs/model.md §11.2): drag and lift coefficients of an immersed disc, its shedding
// frequency, the pressure drop between two probes and the recirculation length, in the benchmark's units.
#pragma once

#include <memory>
#include <vector>

#include "bplbm/core/units.hpp"
#include "bplbm/coupling/coverage.hpp"
#include "bplbm/lbm/fluid.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::analysis {

struct CylinderParams {
  coupling::SolidDisc disc{};                        // obstacle 0 at t = 0 (lattice units, hydraulic radius)
  double diameter = 0.0;                             // its own diameter D [m]
  double reference_velocity = 0.0, viscosity = 0.0;  // U [m/s], nu [m^2/s]
  bool probes = false;                               // delta_p between the two probes below
  double front_x = 0.0, front_y = 0.0, back_x = 0.0, back_y = 0.0;  // [m]
};

/// Summary keys cd, cl (2 F / (rho U^2 D); time means over whole shedding periods where the wake sheds, else
/// the mean over the checks of the last quarter of the run), cd_final, cl_final, strouhal, cl_amplitude,
/// cd_max and shedding_periods (from the lift history of the second half of the run), re (U D / nu),
/// drag_n_per_m, lift_n_per_m, delta_p (Pa, front minus back probe) and recirculation_length (m, from the
/// rear of the disc to where u_x on its axis turns positive again; 0 without a recirculation zone). Series
/// columns cd, cl. `positions`: the discs' current state (moving discs). at_check and at_end are collective.
run::Analysis cylinder(const lbm::Fluid& fluid, const core::Units& units, const CylinderParams& params,
                       std::shared_ptr<const std::vector<coupling::SolidDisc>> positions);

}  // namespace bplbm::analysis
