aalr_add_test(test_jitter_hist SOURCES jitter/test_jitter_hist.c
              ${PROJECT_SOURCE_DIR}/bench/jitter/jitter_ext.c LIBS aalr_rt LABELS "unit")
target_include_directories(test_jitter_hist PRIVATE ${PROJECT_SOURCE_DIR}/bench/jitter)

# aalr-ringbench as a program: signals mid-run, presets against explicit
# counts. It spins both CPUs for seconds, so alone (as ringbench_smoke).
aalr_add_test(test_ring_bench SOURCES ring/test_ring_bench.c LABELS "bench" TIMEOUT 120)
target_compile_definitions(test_ring_bench PRIVATE
                           AALR_RINGBENCH="$<TARGET_FILE:aalr-ringbench>")
add_dependencies(test_ring_bench aalr-ringbench)
set_tests_properties(test_ring_bench PROPERTIES RUN_SERIAL TRUE)
