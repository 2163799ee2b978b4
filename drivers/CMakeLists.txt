add_executable(bplbm-mpi bplbm-mpi.cpp)
target_link_libraries(bplbm-mpi PRIVATE bplbm_scenes PkgConfig::PETSC MPI::MPI_CXX)
set_target_properties(bplbm-mpi PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

add_executable(stream-copy stream-copy.cpp)
target_link_libraries(stream-copy PRIVATE MPI::MPI_CXX)
set_target_properties(stream-copy PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

add_executable(kernel-bench kernel-bench.cpp)
target_link_libraries(kernel-bench PRIVATE bplbm_coupling bplbm_io PkgConfig::PETSC MPI::MPI_CXX)
set_target_properties(kernel-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
