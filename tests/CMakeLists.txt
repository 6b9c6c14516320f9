# One cmocka executable per module, mirroring the source tree. Tests labelled
# "concurrent" exercise threads or processes and also run in the TSan build
# (make test-tsan); every test runs in the ASan/UBSan build (make test-asan).
set(AALR_TEST_BIN ${CMAKE_BINARY_DIR}/tests/bin)

# NOMALLOC: the executable's allocator calls go through tests/support/aalr_nomalloc.h's
# wrappers (ld --wrap), which count them for the no-allocation proofs of [rt] functions.
function(aalr_add_test name)
  cmake_parse_arguments(T "NOMALLOC" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE PkgConfig::CMOCKA Threads::Threads ${T_LIBS})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${AALR_TEST_BIN})
  if(T_NOMALLOC)
    target_link_options(${name} PRIVATE
      -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT}
                       LABELS "${T_LABELS}")
  if(CMAKE_CROSSCOMPILING)
    # cmake/qemu-test.sh: listed in tests/arm64-skip.txt.
    set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
  endif()
endfunction()

add_subdirectory(common)
add_subdirectory(shm)
add_subdirectory(drivers)
add_subdirectory(models)
add_subdirectory(rt)
add_subdirectory(supervisor)
add_subdirectory(hmi)
add_subdirectory(bench)
add_subdirectory(vm)
add_subdirectory(cli)
add_subdirectory(docs)

# The clang pass: every file of this build with clang's reserved-identifier checks (gcc has
# none), so a leading underscore cannot come back.
find_program(AALR_CLANG NAMES clang clang-14)
if(CMAKE_CROSSCOMPILING)
  # The sources are the same as the host build's, which runs this pass; clang's x86
  # target would refuse the arm64 flags of this tree's compile_commands.json.
  add_test(NAME clang_reserved_identifiers
           COMMAND sh -c "echo 'SKIP: clang_reserved_identifiers is a lint of the host build (make test); the arm64 tree has the same sources'; exit 77")
  set_tests_properties(clang_reserved_identifiers PROPERTIES LABELS "lint" SKIP_RETURN_CODE 77)
elseif(AALR_CLANG)
  add_test(NAME clang_reserved_identifiers
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DCLANG=${AALR_CLANG}
                   -P ${PROJECT_SOURCE_DIR}/tools/clang-check.cmake)
  set_tests_properties(clang_reserved_identifiers PROPERTIES LABELS "lint" TIMEOUT 1200)
else()
  message(WARNING "clang not found: the reserved-identifier pass is not a test here "
                  "(tools/debian-packages.txt lists clang; make deps installs it)")
endif()

add_subdirectory(config)
# `make demo` (aalr sim experiments/paper-quick.lua): its parts are tests/hmi/simrun's, the
# script's trials test_script's.
