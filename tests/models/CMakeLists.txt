aalr_add_test(test_dxl_emu SOURCES dxl_emu/test_dxl_emu.c LIBS dxl_emu m LABELS "unit")

# The emulator process on a real pty, the driver's link on the other side.
aalr_add_test(test_dxl_sim SOURCES dxl_emu/test_dxl_sim.c LIBS dxl LABELS "integration")
target_compile_definitions(test_dxl_sim PRIVATE AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>")
add_dependencies(test_dxl_sim aalr-dxl-sim)
aalr_add_test(test_tmodel SOURCES thermal/test_tmodel.c LIBS tmodel m LABELS "unit")

# aalr-heat's summary line is what the note quotes: three joints, 10 -> 40 degC at full power in
# air in about 200 s (paper Fig. 4b); in 20 degC water the cover never gets there.
add_test(NAME aalr_heat_air COMMAND aalr-heat)
set_tests_properties(aalr_heat_air PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "melting starts [0-9]+ s, all liquid [0-9]+ s, cover at 40 degC (19[0-9]|20[0-9]|210) s\n")
add_test(NAME aalr_heat_water COMMAND aalr-heat --water)
set_tests_properties(aalr_heat_water PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "melting starts never, all liquid never, cover at 40 degC never \\(within 600 s\\)\n")

aalr_add_test(test_stroke SOURCES stroke/test_stroke.c LIBS stroke m LABELS "unit")
aalr_add_test(test_servo SOURCES servo/test_servo.c LIBS servo m LABELS "unit")
