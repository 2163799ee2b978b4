add_library(bplbm_parallel STATIC decomposition.cpp)
target_link_libraries(bplbm_parallel PUBLIC bplbm_core MPI::MPI_CXX PRIVATE PkgConfig::PETSC)
