aalr_add_test(test_jitter_hist SOURCES jitter/test_jitter_hist.c
              ${PROJECT_SOURCE_DIR}/bench/jitter/jitter_ext.c LIBS aalr_rt aalr_common
              LABELS "unit")
target_include_directories(test_jitter_hist PRIVATE ${PROJECT_SOURCE_DIR}/bench/jitter)
aalr_add_test(test_jitter_args SOURCES jitter/test_jitter_args.c
              ${PROJECT_SOURCE_DIR}/bench/jitter/jitter_args.c LIBS aalr_rt aalr_common m
              LABELS "unit")
target_include_directories(test_jitter_args PRIVATE ${PROJECT_SOURCE_DIR}/bench/jitter)
aalr_add_test(test_jitter_verify SOURCES jitter/test_jitter_verify.c
              ${PROJECT_SOURCE_DIR}/bench/jitter/jitter_verify.c LIBS aalr_rt m LABELS "unit")
target_include_directories(test_jitter_verify PRIVATE ${PROJECT_SOURCE_DIR}/bench/jitter)

# aalr-dxlbench names a simulator that cannot run apart from one that exited.
add_test(NAME dxlbench_sim_failures
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/dxl/dxlbench_sim.sh $<TARGET_FILE:aalr-dxlbench>)
set_tests_properties(dxlbench_sim_failures PROPERTIES TIMEOUT 120 LABELS "bench")

# aalr-swimbench through a pipe: each line when it is measured.
add_test(NAME swimbench_piped_lines
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/swim/swimbench_piped.sh $<TARGET_FILE:aalr-swimbench>)
set_tests_properties(swimbench_piped_lines PROPERTIES TIMEOUT 300 LABELS "bench")


# aalr-ringbench as a program: signals mid-run, presets against explicit
# counts. It spins both CPUs for seconds, so alone (as ringbench_smoke).
aalr_add_test(test_ring_bench SOURCES ring/test_ring_bench.c LABELS "bench" TIMEOUT 120)
target_compile_definitions(test_ring_bench PRIVATE
                           AALR_RINGBENCH="$<TARGET_FILE:aalr-ringbench>")
add_dependencies(test_ring_bench aalr-ringbench)
set_tests_properties(test_ring_bench PROPERTIES RUN_SERIAL TRUE)

# aalr-jitter --workload servo-sim for 2 s: exit 0, the report's fields, and
# its aalr-sim, segments and private directory gone afterwards. Alone, as the
# other aalr-jitter runs (a SCHED_FIFO task on a 2-core machine).
if(CMAKE_CROSSCOMPILING)
  add_test(NAME jitter_servo_sim_smoke
           COMMAND ${AALR_QEMU_TEST} --native jitter_servo_sim_smoke
                   sh ${CMAKE_CURRENT_SOURCE_DIR}/jitter/servo_sim_smoke.sh $<TARGET_FILE:aalr-jitter>)
  set_tests_properties(jitter_servo_sim_smoke PROPERTIES SKIP_RETURN_CODE 77)
else()
  add_test(NAME jitter_servo_sim_smoke
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/jitter/servo_sim_smoke.sh $<TARGET_FILE:aalr-jitter>)
endif()
set_tests_properties(jitter_servo_sim_smoke PROPERTIES TIMEOUT 120 LABELS "bench" RUN_SERIAL TRUE)
