aalr_add_test(test_dxl_packet SOURCES dxl/test_dxl_packet.c LIBS dxl LABELS "unit")
aalr_add_test(test_dxl_table SOURCES dxl/test_dxl_table.c LIBS dxl m LABELS "unit")
aalr_add_test(test_dxl_link SOURCES dxl/test_dxl_link.c LIBS dxl LABELS "unit")
