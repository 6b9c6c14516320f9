# tests of hmi/simrun
# Its reading of the supervisor's trial lines and the paper's points, without processes.
aalr_add_test(test_simrun_trial SOURCES test_simrun_trial.c LIBS aalr_hmi_simrun aalr_conf m
              LABELS "unit")
# Its files: the script's run folder found under the runs dir, a child's log copied.
aalr_add_test(test_simrun_world SOURCES test_simrun_world.c LIBS aalr_hmi_simrun aalr_conf m
              LABELS "unit")
# `aalr sim` as a process: a child that cannot start, a failing script, SIGINT mid-run.
aalr_add_test(test_simrun SOURCES test_simrun.c LABELS "integration" TIMEOUT 400)
target_compile_definitions(test_simrun PRIVATE AALR_BIN="$<TARGET_FILE:aalr>"
                           AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_simrun aalr aalr-rt aalr-sim aalr-supervisor)
