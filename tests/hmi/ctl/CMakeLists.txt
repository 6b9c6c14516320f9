# tests of hmi/ctl
# `aalr` ctl commands as a process against aalr-sim + aalr-rt + aalr-supervisor (test_sup_proc's
# fixture), and without them.
aalr_add_test(test_ctl SOURCES test_ctl.c
              LIBS aalr_client aalr_shm aalr_status dxl PkgConfig::JANSSON
              LABELS "integration" TIMEOUT 900)
target_compile_definitions(test_ctl PRIVATE AALR="$<TARGET_FILE:aalr>"
                           AALR_RT="$<TARGET_FILE:aalr-rt>" AALR_SIM="$<TARGET_FILE:aalr-sim>"
                           AALR_SUPERVISOR="$<TARGET_FILE:aalr-supervisor>"
                           AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>"
                           AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_ctl aalr aalr-rt aalr-sim aalr-supervisor)
target_include_directories(test_ctl PRIVATE ${PROJECT_SOURCE_DIR}/tests/rt/app)
# `aalr trials` against a stand-in supervisor (this process serves the socket): how a run
# folder is found from what `runs` answers, a relative runs_dir refused.
aalr_add_test(test_ctl_trials SOURCES test_ctl_trials.c LIBS sup_socket PkgConfig::JANSSON
              LABELS "integration" TIMEOUT 120)
target_compile_definitions(test_ctl_trials PRIVATE AALR_BIN="$<TARGET_FILE:aalr>")
add_dependencies(test_ctl_trials aalr)
