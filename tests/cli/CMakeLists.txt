# One ctest per program: `cli_PROGRAM` runs cli_check.sh over PROGRAM.cases
# (--help, --version, and a table of refused command lines, each exit 2 with
# one line naming the flag and no file created). A program gets its test by
# getting a cases file.
file(GLOB AALR_CLI_CASES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cases)
foreach(cases ${AALR_CLI_CASES})
  get_filename_component(prog ${cases} NAME_WE)
  if(NOT TARGET ${prog})
    message(FATAL_ERROR "tests/cli/${prog}.cases: no program ${prog} in this build")
  endif()
  add_test(NAME cli_${prog}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_check.sh $<TARGET_FILE:${prog}> ${cases})
  set_tests_properties(cli_${prog} PROPERTIES LABELS "cli" TIMEOUT 300)
endforeach()
