# tests of hmi/plot: its CSV reader and histogram, then `aalr plot` as a process on run
# folders written with the logger's own row writers; the PNGs are inflated (zlib) and
# their pixels checked.
find_package(ZLIB REQUIRED)
aalr_add_test(test_plot SOURCES test_plot.c png_pixels.c
              LIBS aalr_hmi_plot sup_logger aalr_seq aalr_abi ZLIB::ZLIB m
              LABELS "integration" TIMEOUT 240)
target_include_directories(test_plot PRIVATE ${PROJECT_SOURCE_DIR}/hmi/plot
                           ${PROJECT_SOURCE_DIR}/supervisor/logger
                           ${PROJECT_SOURCE_DIR}/supervisor/script)
target_compile_definitions(test_plot PRIVATE AALR_BIN="$<TARGET_FILE:aalr>")
add_dependencies(test_plot aalr)
