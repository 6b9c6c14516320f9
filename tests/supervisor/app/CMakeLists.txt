# aalr-supervisor's parts (sup_app) without processes.
aalr_add_test(test_sup_app SOURCES test_sup_app.c LIBS sup_app aalr_conf LABELS "unit" NOMALLOC)
# aalr-supervisor as a process against aalr-rt driving aalr-sim (test_rt_sim's fixture):
# the refusal without RT, the lease, kill -9 and a restart, scripts' refusals, SIGTERM.
aalr_add_test(test_sup_proc SOURCES test_sup_proc.c
              LIBS aalr_client aalr_shm aalr_status dxl sup_socket PkgConfig::JANSSON
              LABELS "integration" TIMEOUT 300)
target_compile_definitions(test_sup_proc PRIVATE AALR_RT="$<TARGET_FILE:aalr-rt>"
                           AALR_SIM="$<TARGET_FILE:aalr-sim>"
                           AALR_SUPERVISOR="$<TARGET_FILE:aalr-supervisor>"
                           AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>"
                           AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_sup_proc aalr-rt aalr-sim aalr-supervisor)
target_include_directories(test_sup_proc PRIVATE ${PROJECT_SOURCE_DIR}/models/sim
                           ${PROJECT_SOURCE_DIR}/tests/rt/app) # sim_truth.h, rt_proc.h
# The issue's end to end against aalr-sim, aalr-rt and aalr-supervisor: a script melts the
# joints in air, sweeps 2 x 2 in the water, freezes them in 5 degC water and the stiffness
# probe proves AERIAL; the test works aalr-sim's FIFO (clamp, medium) as the lab assistant.
aalr_add_test(test_sup_e2e SOURCES test_sup_e2e.c
              LIBS aalr_client aalr_shm aalr_status dxl sup_socket PkgConfig::JANSSON
              LABELS "integration" TIMEOUT 900)
target_compile_definitions(test_sup_e2e PRIVATE AALR_RT="$<TARGET_FILE:aalr-rt>"
                           AALR_SIM="$<TARGET_FILE:aalr-sim>"
                           AALR_SUPERVISOR="$<TARGET_FILE:aalr-supervisor>"
                           AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>"
                           AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_sup_e2e aalr-rt aalr-sim aalr-supervisor)
target_include_directories(test_sup_e2e PRIVATE ${PROJECT_SOURCE_DIR}/models/sim
                           ${PROJECT_SOURCE_DIR}/tests/rt/app) # sim_truth.h, rt_proc.h
