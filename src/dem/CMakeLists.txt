# bplbm_dem: discs, contact and bond laws, walls, neighbour search and time integration (docs/model.md §6). Knows
# neither the lattice nor the decomposition.
add_library(bplbm_dem STATIC particles.cpp contact_model.cpp bond_model.cpp walls.cpp cell_list.cpp
            contact_list.cpp integrator.cpp dem_system.cpp packing.cpp preparation.cpp)
target_link_libraries(bplbm_dem PUBLIC bplbm_core)
