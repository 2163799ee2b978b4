# bplbm_coupling: the only bridge between the fluid and the solids (docs/model.md §5): solid fraction geometry,
# coverage of the lattice, momentum exchange, and the two-way coupling of moving particles with the DEM.
add_library(bplbm_coupling STATIC solid_fraction.cpp coverage.cpp field_coverage.cpp particle_coupling.cpp)
target_link_libraries(bplbm_coupling PUBLIC bplbm_lbm bplbm_dem bplbm_parallel MPI::MPI_CXX)
