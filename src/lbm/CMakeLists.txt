add_library(bplbm_lbm STATIC populations.cpp halo.cpp boundary.cpp fluid.cpp)
target_link_libraries(bplbm_lbm PUBLIC bplbm_parallel bplbm_core MPI::MPI_CXX)
