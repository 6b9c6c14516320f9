aalr_add_test(test_jitter_hist SOURCES jitter/test_jitter_hist.c
              ${PROJECT_SOURCE_DIR}/bench/jitter/jitter_ext.c LIBS aalr_rt aalr_common
              LABELS "unit")
target_include_directories(test_jitter_hist PRIVATE ${PROJECT_SOURCE_DIR}/bench/jitter)
aalr_add_test(test_jitter_args SOURCES jitter/test_jitter_args.c
              ${PROJECT_SOURCE_DIR}/bench/jitter/jitter_args.c LIBS aalr_rt aalr_common m
              LABELS "unit")
target_include_directories(test_jitter_args PRIVATE ${PROJECT_SOURCE_DIR}/bench/jitter)
aalr_add_test(test_jitter_verify SOURCES jitter/test_jitter_verify.c
              ${PROJECT_SOURCE_DIR}/bench/jitter/jitter_verify.c LIBS aalr_rt m LABELS "unit")
target_include_directories(test_jitter_verify PRIVATE ${PROJECT_SOURCE_DIR}/bench/jitter)
