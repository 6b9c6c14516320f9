# The run log against rings in shared memory, on both write backends; forks children
# for the private-mount cases (ENOSPC, read-only) and for kill -9 and restart.
aalr_add_test(test_logger SOURCES test_logger.c LIBS sup_logger aalr_ring PkgConfig::JANSSON m
              LABELS "integration;concurrent" TIMEOUT 120)
target_include_directories(test_logger PRIVATE ${PROJECT_SOURCE_DIR}/supervisor/script)
