add_library(bplbm_scenes STATIC schema.cpp scene.cpp obstacles.cpp dem_scene.cpp coupled.cpp wellbore.cpp
            balance.cpp)
target_link_libraries(bplbm_scenes PUBLIC bplbm_analysis bplbm_run bplbm_coupling bplbm_lbm bplbm_dem bplbm_core)
