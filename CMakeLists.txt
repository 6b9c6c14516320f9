cmake_minimum_required(VERSION 3.25)
project(aalr VERSION 0.1.0 LANGUAGES C)

# Real-time control stack of the aerial-aquatic locomotion robot.
# Layers are added in dependency order (README "Layout"): common, shm, rt (ctl, task),
# drivers, models; supervisor and hmi join as their issues land. Each module is one
# static library, and its target_link_libraries line is its arrow in the graph.

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Sanitizer configurations: -DAALR_SANITIZE=address,undefined or =thread.
set(AALR_SANITIZE "" CACHE STRING "Comma-separated -fsanitize= list (empty: none)")
option(AALR_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

add_compile_definitions(_GNU_SOURCE)
add_compile_options(-Wall -Wextra -Werror -Wshadow -Wstrict-prototypes
                    -Wmissing-prototypes -Wpointer-arith -Wformat=2
                    -fno-strict-aliasing)
if(AALR_FUZZ)
  # Coverage for the fuzzers in every library they reach.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(AALR_SANITIZE)
  add_compile_options(-fsanitize=${AALR_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${AALR_SANITIZE})
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# compile_commands.json: the clang pass of the tests (tools/clang-check.cmake) reads it.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(CMAKE_C_COMPILER_ID MATCHES "Clang")
  # C11 7.1.3: no identifier of ours may start with an underscore (make fuzz builds with clang).
  add_compile_options(-Wreserved-identifier -Wreserved-macro-identifier)
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)

include(CTest)

# A cross build's tests run under CMAKE_CROSSCOMPILING_EMULATOR (qemu-user): ctest
# prefixes it to the tests that are programs of the build, and $AALR_EMU hands it to
# the tests that start one themselves (tests/support/aalr_emu.h, the sh tests).
# What qemu-user cannot run skips with its reason (tests/arm64-skip.txt) through
# cmake/qemu-test.sh, the emulator ctest sees.
if(CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " AALR_EMU)
  configure_file(cmake/emulator-env.cmake.in ${CMAKE_BINARY_DIR}/emulator-env.cmake @ONLY)
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
               ${CMAKE_BINARY_DIR}/emulator-env.cmake)
  set(AALR_QEMU_TEST sh ${PROJECT_SOURCE_DIR}/cmake/qemu-test.sh
      ${PROJECT_SOURCE_DIR}/tests/arm64-skip.txt)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${AALR_QEMU_TEST})
endif()

add_subdirectory(common)
add_subdirectory(shm)
add_subdirectory(rt)
add_subdirectory(drivers)
add_subdirectory(models)
add_subdirectory(supervisor)
add_subdirectory(hmi)
add_subdirectory(bench)

if(BUILD_TESTING)
  pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
  add_subdirectory(tests)
endif()
if(AALR_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

include(cmake/package.cmake)
