# One cmocka executable per module, mirroring the source tree. Tests labelled
# "concurrent" exercise threads or processes and also run in the TSan build
# (make test-tsan); every test runs in the ASan/UBSan build (make test-asan).
set(AALR_TEST_BIN ${CMAKE_BINARY_DIR}/tests/bin)

function(aalr_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE PkgConfig::CMOCKA Threads::Threads ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${AALR_TEST_BIN})
  add_test(NAME ${name} COMMAND ${name})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT}
                       LABELS "${T_LABELS}")
endfunction()

add_subdirectory(shm)
add_subdirectory(drivers)
add_subdirectory(models)
add_subdirectory(rt)
add_subdirectory(bench)
add_subdirectory(vm)

# `make demo` stays working: the script's three steps, end to end.
add_test(NAME make_demo COMMAND sh ${CMAKE_SOURCE_DIR}/tools/demo.sh ${CMAKE_BINARY_DIR})
set_tests_properties(make_demo PROPERTIES LABELS "integration" TIMEOUT 120
  PASS_REGULAR_EXPRESSION "cover at 40 degC 19[0-9] s.*model 1180 \\(XW540-T140\\).*= 60\\.029 deg.* 6[01]\\.[0-9][0-9] .*mean speed 4[6-9]\\.[0-9] mm/s.*the paper: 46 mm/s")
