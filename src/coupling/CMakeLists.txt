# bplbm_coupling: the fluid-particle bridge (SPEC §4). So far the solid-fraction geometry.
add_library(bplbm_coupling STATIC solid_fraction.cpp)
target_include_directories(bplbm_coupling PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_features(bplbm_coupling PUBLIC cxx_std_20)
