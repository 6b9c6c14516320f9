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
