add_library(bplbm_io STATIC
  hdf5.cpp
  field_file.cpp
  xdmf.cpp
  checkpoint.cpp
  summary.cpp
  series.cpp
  particle_file.cpp
  array_group.cpp
  digest.cpp
  root_write.cpp)
target_include_directories(bplbm_io PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(bplbm_io PUBLIC bplbm_core PkgConfig::HDF5MPI MPI::MPI_CXX)
