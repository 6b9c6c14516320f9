# common: the few helpers every layer may use: the one-line error convention
# (aalr_err.h), CLOCK_MONOTONIC in ns (aalr_time.h), the CPU's spin and
# prefetch hints (aalr_cpu.h), terminal lines and ptys (aalr_tty.h), the
# command-line convention (aalr_cli.h: strict numbers, help, version, usage
# errors, output files, progress). Depends on nothing of ours.
set(AALR_VERSION_C ${CMAKE_BINARY_DIR}/generated/aalr_version.c)
add_custom_target(aalr_version_gen
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${AALR_VERSION_C}
          -DFALLBACK=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/tools/version.cmake
  BYPRODUCTS ${AALR_VERSION_C}
  COMMENT "version: git describe")
add_library(aalr_common STATIC aalr_err.c aalr_tty.c aalr_tty_baud.c aalr_cli.c aalr_cli_prog.c
            ${AALR_VERSION_C})
add_dependencies(aalr_common aalr_version_gen)
target_include_directories(aalr_common PUBLIC .)

# conf/: the one INI file aalr-rt, aalr-sim and aalr-supervisor read (Debian's libinih),
# strict, into plain values (aalr_conf.h); each program turns its sections into its own
# configs. In common/ because the supervisor may include neither rt/ nor drivers/.
pkg_check_modules(INIH REQUIRED IMPORTED_TARGET GLOBAL inih)
add_library(aalr_conf STATIC conf/conf.c conf/conf_keys.c conf/conf_check.c conf/conf_ref.c)
target_include_directories(aalr_conf PUBLIC conf)
target_link_libraries(aalr_conf PRIVATE aalr_common PkgConfig::INIH)

# aalr-conf-reference: docs/config.md from the key table (make config-reference writes it,
# ctest conf_reference compares). A tool of the tree, not installed.
add_executable(aalr-conf-reference conf/conf_ref_main.c)
target_link_libraries(aalr-conf-reference PRIVATE aalr_conf aalr_common)
