aalr_add_test(test_aalr_cli SOURCES test_aalr_cli.c LIBS aalr_common LABELS "unit")
