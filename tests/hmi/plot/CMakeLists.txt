# tests of hmi/plot: its CSV reader and histogram, then `aalr plot` as a process on run
# folders written with the logger's own row writers; the PNGs are inflated (zlib) and
# their pixels checked. gnuplot (gnuplot-nox) runs as aalr plot's child.
find_package(ZLIB)
if(NOT ZLIB_FOUND)
  # A cross tree whose sysroot lacks zlib1g-dev:arm64 (tools/deps-arm64.sh installs it):
  # the configure goes on, and the test says why it did not run.
  add_test(NAME test_plot
           COMMAND sh -c "echo 'SKIP: test_plot needs zlib (zlib1g-dev) to read the PNGs'; exit 77")
  set_tests_properties(test_plot PROPERTIES LABELS "integration" SKIP_RETURN_CODE 77)
  return()
endif()
aalr_add_test(test_plot SOURCES test_plot.c png_pixels.c
              LIBS aalr_hmi_plot sup_logger aalr_seq aalr_abi ZLIB::ZLIB m
              LABELS "integration" TIMEOUT 240)
target_include_directories(test_plot PRIVATE ${PROJECT_SOURCE_DIR}/hmi/plot
                           ${PROJECT_SOURCE_DIR}/supervisor/logger
                           ${PROJECT_SOURCE_DIR}/supervisor/script)
target_compile_definitions(test_plot PRIVATE AALR_BIN="$<TARGET_FILE:aalr>")
add_dependencies(test_plot aalr)
