find_package(GTest REQUIRED)

# Open MPI as root (CI) and with more ranks than cores.
set(BPLBM_MPI_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
set(BPLBM_MPIEXEC ${MPIEXEC_EXECUTABLE} --oversubscribe)

# Serial unit tests.
add_executable(unit_tests unit/test_config.cpp unit/test_collision.cpp unit/test_solid_fraction.cpp unit/test_dem_collision.cpp unit/test_dem_bonds.cpp unit/test_dem_energy.cpp unit/test_dem_friction.cpp unit/test_dem_cell_list.cpp unit/test_dem_packing.cpp unit/test_dem_state.cpp unit/test_dem_circle_wall.cpp unit/test_dem_preparation.cpp unit/test_name_tables.cpp unit/test_time_step.cpp unit/test_balance.cpp)
target_link_libraries(unit_tests PRIVATE bplbm_scenes bplbm_run bplbm_coupling bplbm_lbm bplbm_dem bplbm_core GTest::gtest_main)
# The io module's serial tests (summary, series, XDMF text, serial HDF5 files); the parallel ones are mpi_io.
target_sources(unit_tests PRIVATE unit/test_io_serial.cpp)
target_link_libraries(unit_tests PRIVATE bplbm_io)
add_test(NAME unit COMMAND unit_tests)

# MPI tests, run at several rank counts.
add_executable(mpi_io_tests mpi/test_io.cpp)
target_link_libraries(mpi_io_tests PRIVATE bplbm_io GTest::gtest)
add_executable(mpi_lattice_tests mpi/test_lattice.cpp mpi/test_coupling.cpp mpi/petsc_main.cpp)
target_link_libraries(mpi_lattice_tests PRIVATE bplbm_coupling bplbm_lbm PkgConfig::PETSC GTest::gtest)
foreach(np 2 3 4)
  add_test(NAME mpi_io_np${np} COMMAND ${BPLBM_MPIEXEC} -np ${np} $<TARGET_FILE:mpi_io_tests>)
  add_test(NAME mpi_lattice_np${np} COMMAND ${BPLBM_MPIEXEC} -np ${np} $<TARGET_FILE:mpi_lattice_tests>)
  set_tests_properties(mpi_io_np${np} mpi_lattice_np${np} PROPERTIES ENVIRONMENT "${BPLBM_MPI_ENV}")
endforeach()
# Particles over ranks against the one-rank run, also on 1 and 8 ranks and a 1 x 4 grid.
add_executable(mpi_dem_tests mpi/test_dem_exchange.cpp mpi/petsc_main.cpp)
target_link_libraries(mpi_dem_tests PRIVATE bplbm_run bplbm_dem bplbm_parallel PkgConfig::PETSC GTest::gtest)
foreach(np 1 2 3 4 8)
  add_test(NAME mpi_dem_np${np} COMMAND ${BPLBM_MPIEXEC} -np ${np} $<TARGET_FILE:mpi_dem_tests>)
  set_tests_properties(mpi_dem_np${np} PROPERTIES ENVIRONMENT "${BPLBM_MPI_ENV}")
endforeach()
add_test(NAME mpi_dem_np4_grid1x4 COMMAND ${BPLBM_MPIEXEC} -np 4 $<TARGET_FILE:mpi_dem_tests>
         -da_processors_x 1 -da_processors_y 4)
set_tests_properties(mpi_dem_np4_grid1x4 PROPERTIES ENVIRONMENT "${BPLBM_MPI_ENV}")
add_test(NAME mpi_lattice_np4_grid4x1 COMMAND ${BPLBM_MPIEXEC} -np 4 $<TARGET_FILE:mpi_lattice_tests>
         -da_processors_x 4 -da_processors_y 1)
set_tests_properties(mpi_lattice_np4_grid4x1 PROPERTIES ENVIRONMENT "${BPLBM_MPI_ENV}")

# Regression: shipped scenes against analytic values (tests/regression/regress.py documents each check).
find_program(BPLBM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(REGRESS ${BPLBM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/regression/regress.py
    --build ${PROJECT_BINARY_DIR} --inputs ${PROJECT_SOURCE_DIR}/inputs --tools ${PROJECT_SOURCE_DIR}/tools
    --work ${CMAKE_CURRENT_BINARY_DIR}/regression-out --mpiexec ${MPIEXEC_EXECUTABLE})
foreach(check poiseuille_trt poiseuille_bgk_order poiseuille_rr_order taylor_green_order taylor_green_rr_order
        taylor_green_low_viscosity double_shear_layer
        decomposition_bitwise restart_bitwise interrupt_resume interrupt_preparation damaged_checkpoint output_dir
        io_faults bad_sample coupled_unstable
        closed_box_mass channel_pressure bad_input xdmf stability_guard dfg
        moving_disc_galilean dem_collision bond_tension dem_decomposition dem_decomposed settling_disc
        coupled_restart
        dem_restart pressure_schedule disc_in_channel wellbore_small
        wellbore_restart)
  add_test(NAME regression_${check} COMMAND ${REGRESS} ${check})
  set_tests_properties(regression_${check} PROPERTIES ENVIRONMENT "${BPLBM_MPI_ENV}" TIMEOUT 600)
endforeach()
# The wellbore runs are the longest, and wellbore_small asserts its wall time (<= 300 s on 2 ranks):
# they run alone, not beside other tests on the same cores.
set_tests_properties(regression_wellbore_small regression_wellbore_restart PROPERTIES RUN_SERIAL TRUE)
# ParaView is not needed to build or test; where pvbatch is installed this also opens the output with it.
add_test(NAME regression_paraview COMMAND ${REGRESS} paraview)
set_tests_properties(regression_paraview PROPERTIES ENVIRONMENT "${BPLBM_MPI_ENV}" TIMEOUT 600 SKIP_RETURN_CODE 77)
