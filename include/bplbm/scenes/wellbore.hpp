// The wellbore analysis' keys (analysis.type = "wellbore"): the initial cavity and the two probes.
#pragma once

#include "bplbm/analysis/wellbore.hpp"
#include "bplbm/core/config.hpp"

namespace bplbm::scenes {

/// analysis.cavity, probe_a, probe_b, read before the fluid exists. Throws core::InputError with file, line
/// and key.
analysis::WellboreParams read_wellbore_input(const core::Config& cfg);

}  // namespace bplbm::scenes
