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

# The build's record (core/build_info.hpp): the git commit is written at every build, into a generated
# source that changes only with the commit or the tree's state.
set(BPLBM_GIT_SOURCE ${CMAKE_CURRENT_BINARY_DIR}/build_info_git.cpp)
add_custom_target(bplbm_git_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUT=${BPLBM_GIT_SOURCE}
          -P ${PROJECT_SOURCE_DIR}/cmake/build-info.cmake
  BYPRODUCTS ${BPLBM_GIT_SOURCE}
  COMMENT "git commit of the build")
target_sources(bplbm_core PRIVATE ${BPLBM_GIT_SOURCE})
add_dependencies(bplbm_core bplbm_git_info)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/build_info.cpp PROPERTIES COMPILE_DEFINITIONS
  "BPLBM_VERSION=\"${PROJECT_VERSION}\";BPLBM_COMPILER=\"${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}\";BPLBM_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\"")
