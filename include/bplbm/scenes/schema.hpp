// Every input key of the program, declared in one place with type, unit, default, range and help text; the
// choices of the models chosen by name come from their name tables (core/name_table.hpp). inputs/README.md
// is generated from it (`bplbm-mpi --help-keys`).
#pragma once

#include "bplbm/core/config.hpp"

namespace bplbm::scenes {

const core::Schema& input_schema();

}  // namespace bplbm::scenes
