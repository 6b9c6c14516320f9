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
