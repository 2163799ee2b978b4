# bplbm_core: errors, configuration, logging, timers, units. Every src/core/*.cpp is part of it.
file(GLOB BPLBM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(bplbm_core STATIC ${BPLBM_CORE_SOURCES})
target_include_directories(bplbm_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_features(bplbm_core PUBLIC cxx_std_20)
# toml++ is an implementation detail of config.cpp (not in any public header). Its imported target carries
# -DTOML_HEADER_ONLY=0 -DTOML_SHARED_LIB=1 (the compiled library); config.cpp refuses to build without them.
target_link_libraries(bplbm_core
  PRIVATE tomlplusplus::tomlplusplus
  PUBLIC MPI::MPI_CXX)
