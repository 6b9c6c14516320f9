aalr_add_test(test_dxl_emu SOURCES dxl_emu/test_dxl_emu.c LIBS dxl_emu m LABELS "unit")

# The emulator process on a real pty, the driver's link on the other side.
aalr_add_test(test_dxl_sim SOURCES dxl_emu/test_dxl_sim.c LIBS dxl LABELS "integration")
target_compile_definitions(test_dxl_sim PRIVATE AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>")
add_dependencies(test_dxl_sim aalr-dxl-sim)
aalr_add_test(test_tmodel SOURCES thermal/test_tmodel.c LIBS tmodel m LABELS "unit")
