# bplbm_dem: discs, contact and bond laws, walls, neighbour search and time integration (docs/model.md §6), and
# their spread over ranks (particle_exchange: owners, ghosts, migration; docs/model.md §9). Knows nothing of the
# lattice; takes the ranks' boxes from the decomposition.
add_library(bplbm_dem STATIC particles.cpp contact_model.cpp bond_model.cpp walls.cpp cell_list.cpp
            contact_list.cpp integrator.cpp dem_system.cpp packing.cpp preparation.cpp particle_exchange.cpp)
target_link_libraries(bplbm_dem PUBLIC bplbm_parallel bplbm_core MPI::MPI_CXX)
