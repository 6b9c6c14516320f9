# aalr-rt as a process against aalr-dxl-sim, driven through shm/client as the supervisor
# will: start, status, torque, strokes, refusals, the lease, signals, telemetry.
aalr_add_test(test_aalr_rt SOURCES test_aalr_rt.c LIBS aalr_client dxl LABELS "integration"
              TIMEOUT 300)
target_compile_definitions(test_aalr_rt PRIVATE AALR_RT="$<TARGET_FILE:aalr-rt>"
                           AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>"
                           AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_aalr_rt aalr-rt aalr-dxl-sim)
# The cycle itself on the test's thread over a pty bus: its no-allocation proof, both bus
# modes; concurrent: the sensor readers run beside it in the process.
aalr_add_test(test_rtapp_cycle SOURCES test_rtapp_cycle.c LIBS aalr_rtapp aalr_client dxl
              LABELS "integration;concurrent" TIMEOUT 120 NOMALLOC)
target_compile_definitions(test_rtapp_cycle PRIVATE AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>")
add_dependencies(test_rtapp_cycle aalr-dxl-sim)
# The configuration file to every module's config.
aalr_add_test(test_rtapp_conf SOURCES test_rtapp_conf.c LIBS aalr_rtapp LABELS "unit")
target_compile_definitions(test_rtapp_conf PRIVATE AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
# aalr-rt driving aalr-sim: both processes on one copy of config/sim.ini, the plant's truth
# read from the sim's segment, faults through its FIFO; the system's behaviour end to end.
aalr_add_test(test_rt_sim SOURCES test_rt_sim.c
              LIBS aalr_client aalr_shm aalr_status dxl model_xw540 model_thermal m
              LABELS "integration" TIMEOUT 300)
target_compile_definitions(test_rt_sim PRIVATE AALR_RT="$<TARGET_FILE:aalr-rt>"
                           AALR_SIM="$<TARGET_FILE:aalr-sim>"
                           AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>"
                           AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_rt_sim aalr-rt aalr-sim aalr-dxl-sim)
target_include_directories(test_rt_sim PRIVATE ${PROJECT_SOURCE_DIR}/models/sim ${CMAKE_CURRENT_SOURCE_DIR}) # sim_truth.h, rt_proc.h (for aalr_stack.h)
# The joints' melt under the PID (about two minutes of plant time): its own ctest.
add_test(NAME test_rt_sim_heat COMMAND test_rt_sim heat)
set_tests_properties(test_rt_sim_heat PROPERTIES TIMEOUT 400 LABELS "integration" SKIP_RETURN_CODE 77)
# config/sim.ini as shipped (no relaxed timeouts): 20 strokes without a fault, on a loaded
# 2-core machine too (make demo runs sim.ini as shipped). Its comments say what the VM's
# stalls ask of it.
add_test(NAME test_rt_sim_shipped COMMAND test_rt_sim shipped)
set_tests_properties(test_rt_sim_shipped PROPERTIES TIMEOUT 120 LABELS "integration;soak"
                     SKIP_RETURN_CODE 77)
