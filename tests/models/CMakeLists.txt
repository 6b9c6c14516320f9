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

# aalr-model's contracts: the heating time in its summary and its JSON, the stiffness table,
# and usage errors with exit 2.
add_test(NAME aalr_model_heat COMMAND aalr-model heat)
set_tests_properties(aalr_model_heat PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "cover at 40 degC (19[0-9]|20[0-9]|210) s\n")
add_test(NAME aalr_model_heat_json COMMAND aalr-model heat --json)
set_tests_properties(aalr_model_heat_json PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "\"melt_start_s\":5[0-9]\\.[0-9],\"all_liquid_s\":1[67][0-9]\\.[0-9],\"time_to_target_s\":(19[0-9]|20[0-9])\\.[0-9]}\n$")
add_test(NAME aalr_model_stiffness_json COMMAND aalr-model stiffness --step 0.5 --json)
set_tests_properties(aalr_model_stiffness_json PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "^{\"model\":\"stiffness\",\"rows\":\\[{\"liquid\":0.000,\"k_j_nm_rad\":0.05[34][0-9]*,[^]]*{\"liquid\":0.500,[^]]*{\"liquid\":1.000,\"k_j_nm_rad\":0.00[56][0-9]*,[^]]*\\]}\n$")
# (a PASS_REGULAR_EXPRESSION would make ctest ignore the exit code: the shell checks both)
add_test(NAME aalr_model_bad_number
  COMMAND sh -c "out=$(\"$0\" heat --duty 1.5 2>&1); test $? -eq 2 || exit 1; case \"$out\" in *'--duty 1.5: want a number in [0, 1]'*) exit 0;; esac; exit 1" $<TARGET_FILE:aalr-model>)
set_tests_properties(aalr_model_bad_number PROPERTIES LABELS "integration")
add_test(NAME aalr_model_unknown COMMAND sh -c "\"$0\" fly; test $? -eq 2" $<TARGET_FILE:aalr-model>)
set_tests_properties(aalr_model_unknown PROPERTIES LABELS "integration")
aalr_add_test(test_hydro SOURCES hydro/test_hydro.c LIBS hydro m LABELS "unit")
aalr_add_test(test_body SOURCES body/test_body.c LIBS body m LABELS "unit")
aalr_add_test(test_swim SOURCES swim/test_swim.c LIBS swim m LABELS "unit")
