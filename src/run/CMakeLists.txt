add_library(bplbm_run STATIC time_step.cpp time_loop.cpp fluid_monitor.cpp dem_monitor.cpp dem_state_io.cpp
                             particle_output.cpp output_dir.cpp)
target_link_libraries(bplbm_run PUBLIC bplbm_coupling bplbm_lbm bplbm_dem bplbm_io bplbm_core)
