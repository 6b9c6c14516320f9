aalr_add_test(test_jitter_hist SOURCES jitter/test_jitter_hist.c
              ${PROJECT_SOURCE_DIR}/bench/jitter/jitter_ext.c LIBS aalr_rt LABELS "unit")
target_include_directories(test_jitter_hist PRIVATE ${PROJECT_SOURCE_DIR}/bench/jitter)
