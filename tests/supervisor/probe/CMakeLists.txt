# The stiffness probe on synthetic status sequences (a fake RT side over clamped servos).
aalr_add_test(test_probe SOURCES test_probe.c LIBS sup_probe m LABELS "unit" NOMALLOC)
# The probe against aalr-sim's stiffness fixture and aalr-rt, real processes: solid joints
# read rigid, liquid ones not.
aalr_add_test(test_probe_sim SOURCES test_probe_sim.c
              LIBS sup_probe aalr_client aalr_shm aalr_status dxl m LABELS "integration"
              TIMEOUT 300)
target_compile_definitions(test_probe_sim PRIVATE AALR_RT="$<TARGET_FILE:aalr-rt>"
                           AALR_SIM="$<TARGET_FILE:aalr-sim>"
                           AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>"
                           AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_probe_sim aalr-rt aalr-sim aalr-dxl-sim)
target_include_directories(test_probe_sim PRIVATE ${PROJECT_SOURCE_DIR}/models/sim # sim_truth.h
                           ${PROJECT_SOURCE_DIR}/tests/rt/app)                     # rt_proc.h
