pkg_check_modules(CK REQUIRED IMPORTED_TARGET ck)

add_executable(aalr-ringbench ring/ring_bench.c)
target_link_libraries(aalr-ringbench PRIVATE aalr_common aalr_ring aalr_shm PkgConfig::CK
                      Threads::Threads rt m)

# --workload servo-sim runs aalr-rt's cycle (the library aalr-rt links) against the
# aalr-sim beside it.
add_executable(aalr-jitter jitter/jitter.c jitter/jitter_args.c jitter/jitter_verify.c
               jitter/jitter_report.c jitter/jitter_ext.c jitter/jitter_servo.c)
target_link_libraries(aalr-jitter PRIVATE aalr_rtapp aalr_rt aalr_common m)
target_include_directories(aalr-jitter PRIVATE ${PROJECT_SOURCE_DIR}/models/sim)
target_compile_definitions(aalr-jitter PRIVATE
                           JX_SERVO_CONFIG="${PROJECT_SOURCE_DIR}/config/sim.ini")
add_dependencies(aalr-jitter aalr-sim)

add_executable(aalr-dxlbench dxl/dxl_bench.c)
target_link_libraries(aalr-dxlbench PRIVATE dxl aalr_common)
add_dependencies(aalr-dxlbench aalr-dxl-sim)

# The run logger's drain rate, io_uring against pwrite, through a POSIX shm ring.
add_executable(aalr-logbench log/log_bench.c)
target_link_libraries(aalr-logbench PRIVATE sup_logger aalr_ring aalr_common Threads::Threads rt)

add_executable(aalr-swimbench swim/swim_bench.c)
target_link_libraries(aalr-swimbench PRIVATE model_swim aalr_common m)

# Smoke run: small counts, every record checked (a wrong one exits 1). The
# figures it prints mean nothing; `make bench` measures. Not under TSan:
# ck_ring synchronises with compiler barriers, which TSan cannot see.
if(BUILD_TESTING)
  if(CMAKE_CROSSCOMPILING)
    # The thread cases only: under qemu-user the forked peer of the shm cases takes
    # the segment for stale (tests/support/aalr_emu.h, AALR_EMU_WHY_PROC_STAT).
    add_test(NAME ringbench_smoke COMMAND aalr-ringbench --quick --json --ipc thread)
  else()
    add_test(NAME ringbench_smoke COMMAND aalr-ringbench --quick --json)
  endif()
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
           COMMAND sh -c "out=$($AALR_EMU \"$0\" -D 1.5 --allow-degraded --json - 2>/dev/null) && echo \"$out\" | grep -q '\"duration_s\": 1.5,' && echo \"$out\" | grep -q '\"expected\": 1500,'"
           $<TARGET_FILE:aalr-jitter>)
  set_tests_properties(jitter_fraction PROPERTIES TIMEOUT 60 LABELS "bench" RUN_SERIAL TRUE)
  if(CMAKE_CROSSCOMPILING_EMULATOR)
    # The bench execs its simulator itself, and without binfmt_misc the kernel cannot
    # run an arm64 one: --sim names a host script that runs it under the emulator
    # (the default lookup, next to /proc/self/exe, is what only a Pi or binfmt shows).
    file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/emu/aalr-dxl-sim
         CONTENT "#!/bin/sh\nexec ${AALR_EMU} $<TARGET_FILE:aalr-dxl-sim> \"$@\"\n"
         FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                          WORLD_READ WORLD_EXECUTE)
    add_test(NAME dxlbench_smoke COMMAND aalr-dxlbench --cycles 200 --json
             --sim ${CMAKE_BINARY_DIR}/emu/aalr-dxl-sim)
    set_tests_properties(dxlbench_smoke PROPERTIES SKIP_RETURN_CODE 77)
  else()
    add_test(NAME dxlbench_smoke COMMAND aalr-dxlbench --cycles 200 --json)
  endif()
  set_tests_properties(dxlbench_smoke PROPERTIES TIMEOUT 120 LABELS "bench")
  # Usage errors still exit 2 (failed cycles no longer do without --strict).
  add_test(NAME dxlbench_bad_cycles COMMAND sh -c "$AALR_EMU \"$0\" --cycles 20x 2>/dev/null; test $? -eq 2"
           $<TARGET_FILE:aalr-dxlbench>)
  set_tests_properties(dxlbench_bad_cycles PROPERTIES TIMEOUT 60 LABELS "bench")
  # Every record written on both backends (a loss exits 1); the figures mean nothing.
  if(CMAKE_CROSSCOMPILING)
    # qemu-user 7.2 does not implement io_uring (io_uring_setup: ENOSYS): the Pi's
    # build measures the pwrite fallback there; make test-vm and the Pi run both.
    add_test(NAME logbench_smoke COMMAND aalr-logbench --quick --backend pwrite --json)
    set_tests_properties(logbench_smoke PROPERTIES TIMEOUT 120 LABELS "bench"
      PASS_REGULAR_EXPRESSION "\"backend\":\"pwrite\",\"records\":20000,")
  else()
    add_test(NAME logbench_smoke COMMAND aalr-logbench --quick --json)
    set_tests_properties(logbench_smoke PROPERTIES TIMEOUT 120 LABELS "bench"
      PASS_REGULAR_EXPRESSION "\"backend\":\"io_uring\",\"records\":20000,.*\"backend\":\"pwrite\",\"records\":20000,")
  endif()
  add_test(NAME logbench_bad_records COMMAND sh -c "$AALR_EMU \"$0\" --records 5x 2>/dev/null; test $? -eq 2"
           $<TARGET_FILE:aalr-logbench>)
  set_tests_properties(logbench_bad_records PROPERTIES TIMEOUT 60 LABELS "bench")
  add_test(NAME swimbench_smoke COMMAND aalr-swimbench --quick --json)
  set_tests_properties(swimbench_smoke PROPERTIES TIMEOUT 300 LABELS "bench"
    PASS_REGULAR_EXPRESSION "\"runs\":336,.*\"offset_deg\":0,\"accel_reg\":0,\"amplitude_deg\":120,\"freq_hz\":1.0,")
endif()
