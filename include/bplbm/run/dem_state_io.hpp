// The DEM's state (dem::DemState) as a checkpoint group (io::ArrayGroup), and the StatePart that puts a
// replicated DEM into every checkpoint of a coupled scene.
#pragma once

#include <memory>

#include "bplbm/dem/dem_system.hpp"
#include "bplbm/io/array_group.hpp"
#include "bplbm/run/stage.hpp"

namespace bplbm::run {

/// Arrays: particle_* (one entry per particle), bond_* (per intact bond), break_* (per failure so far),
/// pair_* (per listed particle pair), wall_* (per listed wall contact); scalars step and time_s.
io::ArrayGroup dem_state_group(const dem::DemState& state);
/// Throws std::invalid_argument for arrays of inconsistent length; core::IoError for a missing array.
dem::DemState dem_state_from_group(const io::ArrayGroup& group);

/// Group "dem": saves system->state(), restores it with system->restore().
StatePart dem_state_part(std::shared_ptr<dem::DemSystem> system);

}  // namespace bplbm::run
