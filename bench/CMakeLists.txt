pkg_check_modules(CK REQUIRED IMPORTED_TARGET ck)

add_executable(aalr-ringbench ring/ring_bench.c)
target_link_libraries(aalr-ringbench PRIVATE aalr_common aalr_ring aalr_shm PkgConfig::CK
                      Threads::Threads rt m)

add_executable(aalr-jitter jitter/jitter.c jitter/jitter_args.c jitter/jitter_verify.c
               jitter/jitter_report.c jitter/jitter_ext.c)
target_link_libraries(aalr-jitter PRIVATE aalr_rt aalr_common m)

add_executable(aalr-dxlbench dxl/dxl_bench.c)
target_link_libraries(aalr-dxlbench PRIVATE dxl aalr_common)
add_dependencies(aalr-dxlbench aalr-dxl-sim)

add_executable(aalr-swimbench swim/swim_bench.c)
target_link_libraries(aalr-swimbench PRIVATE model_swim aalr_common m)

# Smoke run: small counts, every record checked (a wrong one exits 1). The
# figures it prints mean nothing; `make bench` measures. Not under TSan:
# ck_ring synchronises with compiler barriers, which TSan cannot see.
if(BUILD_TESTING)
  add_test(NAME ringbench_smoke COMMAND aalr-ringbench --quick --json)
  set_tests_properties(ringbench_smoke PROPERTIES TIMEOUT 300 LABELS "bench" RUN_SERIAL TRUE)
  # One second of the task, degraded if need be; the files must come out.
  add_test(NAME jitter_smoke COMMAND aalr-jitter -D 1 --allow-degraded
           --histfile ${CMAKE_BINARY_DIR}/jitter-smoke.hist
           --json ${CMAKE_BINARY_DIR}/jitter-smoke.json)
  set_tests_properties(jitter_smoke PROPERTIES TIMEOUT 60 LABELS "bench" RUN_SERIAL TRUE)
  # -D 1.5 ran 1 s when atoi read it: the run follows the fraction (the
  # expected count is the duration over the period), and --json - is one
  # object on stdout with the report beside it on stderr.
  add_test(NAME jitter_fraction
           COMMAND sh -c "out=$(\"$0\" -D 1.5 --allow-degraded --json - 2>/dev/null) && echo \"$out\" | grep -q '\"duration_s\": 1.5,' && echo \"$out\" | grep -q '\"expected\": 1500,'"
           $<TARGET_FILE:aalr-jitter>)
  set_tests_properties(jitter_fraction PROPERTIES TIMEOUT 60 LABELS "bench" RUN_SERIAL TRUE)
  add_test(NAME dxlbench_smoke COMMAND aalr-dxlbench --cycles 200 --json)
  set_tests_properties(dxlbench_smoke PROPERTIES TIMEOUT 120 LABELS "bench")
  # Usage errors still exit 2 (failed cycles no longer do without --strict).
  add_test(NAME dxlbench_bad_cycles COMMAND sh -c "\"$0\" --cycles 20x 2>/dev/null; test $? -eq 2"
           $<TARGET_FILE:aalr-dxlbench>)
  set_tests_properties(dxlbench_bad_cycles PROPERTIES TIMEOUT 60 LABELS "bench")
  add_test(NAME swimbench_smoke COMMAND aalr-swimbench --quick --json)
  set_tests_properties(swimbench_smoke PROPERTIES TIMEOUT 300 LABELS "bench"
    PASS_REGULAR_EXPRESSION "\"runs\":336,.*\"offset_deg\":0,\"accel_reg\":0,\"amplitude_deg\":120,\"freq_hz\":1.0,")
endif()
