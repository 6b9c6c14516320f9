# tests of hmi/top
# The model of the screen (and the notifications' lines), without a terminal.
aalr_add_test(test_top_model SOURCES test_top_model.c
              LIBS aalr_hmi_top sup_socket PkgConfig::JANSSON LABELS "unit" NOMALLOC)
