aalr_add_test(test_dxl_emu SOURCES dxl_emu/test_dxl_emu.c LIBS dxl_emu m LABELS "unit")
