add_library(bplbm_scenes STATIC schema.cpp scene.cpp)
target_link_libraries(bplbm_scenes PUBLIC bplbm_run bplbm_lbm bplbm_core)
