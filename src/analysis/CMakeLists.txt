add_library(bplbm_analysis STATIC flow.cpp cylinder.cpp settling.cpp wellbore.cpp dem.cpp)
target_link_libraries(bplbm_analysis PUBLIC bplbm_run bplbm_coupling bplbm_lbm bplbm_dem bplbm_core)
