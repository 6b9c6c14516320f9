aalr_add_test(test_dxl_emu SOURCES dxl_emu/test_dxl_emu.c LIBS dxl_emu m LABELS "unit")

# The emulator process on a real pty, the driver's link on the other side.
aalr_add_test(test_dxl_sim SOURCES dxl_emu/test_dxl_sim.c LIBS dxl LABELS "integration" TIMEOUT 120)
target_compile_definitions(test_dxl_sim PRIVATE AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>")
add_dependencies(test_dxl_sim aalr-dxl-sim)
aalr_add_test(test_tmodel SOURCES thermal/test_tmodel.c LIBS model_thermal m LABELS "unit" NOMALLOC)

# aalr-heat's summary line is what the note quotes: three joints, 10 -> 40 degC at full power in
# air in about 200 s (paper Fig. 4b); in 20 degC water the cover never gets there.
add_test(NAME aalr_heat_air COMMAND aalr-heat)
set_tests_properties(aalr_heat_air PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "melting starts [0-9]+ s, all liquid [0-9]+ s, cover at 40 degC (19[0-9]|20[0-9]|210) s\n")
add_test(NAME aalr_heat_water COMMAND aalr-heat --water)
set_tests_properties(aalr_heat_water PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "melting starts never, all liquid never, cover at 40 degC never \\(within 600 s\\)\n")

aalr_add_test(test_xw540 SOURCES xw540/test_xw540.c LIBS model_xw540 m LABELS "unit" NOMALLOC)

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
  COMMAND sh -c "out=$($AALR_EMU \"$0\" heat --duty 1.5 2>&1); test $? -eq 2 || exit 1; case \"$out\" in *'--duty 1.5: want a number in [0, 1]'*) exit 0;; esac; exit 1" $<TARGET_FILE:aalr-model>)
set_tests_properties(aalr_model_bad_number PROPERTIES LABELS "integration")
add_test(NAME aalr_model_unknown COMMAND sh -c "$AALR_EMU \"$0\" fly; test $? -eq 2" $<TARGET_FILE:aalr-model>)
set_tests_properties(aalr_model_unknown PROPERTIES LABELS "integration")
aalr_add_test(test_hydro SOURCES hydro/test_hydro.c LIBS model_hydro m LABELS "unit")
aalr_add_test(test_body SOURCES body/test_body.c LIBS model_body m LABELS "unit")
aalr_add_test(test_swim SOURCES swim/test_swim.c LIBS model_swim m LABELS "unit" NOMALLOC)

# aalr-model sweep, point and force: the paper's figures as the tool prints them (models.md 9).
add_test(NAME aalr_model_sweep COMMAND aalr-model sweep)
set_tests_properties(aalr_model_sweep PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "\n    120  1[56]\\.[0-9]  [^\n]* 4[1-4]\\.[0-9] \nbest 4[1-4]\\.[0-9] mm/s at 120 deg, 1 Hz\n$")
add_test(NAME aalr_model_sweep_json COMMAND aalr-model sweep --amplitude 60:120:60 --freq 0.3:1.0:0.7 --json)
set_tests_properties(aalr_model_sweep_json PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "^{\"model\":\"sweep\",[^\n]*{\"amplitude_deg\":60,\"freq_hz\":0.3,\"speed_mm_s\":1[12]\\.[0-9]+,[^\n]*\"best\":{\"amplitude_deg\":120,\"freq_hz\":1,\"speed_mm_s\":4[1-4]\\.[0-9]+}}\n$")
add_test(NAME aalr_model_point_accel COMMAND aalr-model point --amplitude 110 --freq 1.0 --accel 100 --json)
set_tests_properties(aalr_model_point_accel PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "\"accel_reg\":100,[^\n]*\"speed_mm_s\":4[6-9]\\.[0-9]+,")
add_test(NAME aalr_model_force COMMAND aalr-model force --amplitude 120 --freq 1.0 --json)
set_tests_properties(aalr_model_force PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "\"body\":\"held\",[^\n]*\"fy_mean_n\":0\\.(8[5-9]|9[0-3])[0-9]*,\"fy_max_n\":5\\.[4-9][0-9]*,\"fy_min_n\":-3\\.[5-9][0-9]*,")
# The trace and the CSV: their headers, one row per 10 ms / per rep, exit 0.
add_test(NAME aalr_model_trace_csv
  COMMAND sh -c "d=$(mktemp -d) && $AALR_EMU \"$0\" point --amplitude 120 --freq 1 --trace $d/t.csv --trace-ms 10 >/dev/null && $AALR_EMU \"$0\" sweep --amplitude 60:120:60 --freq 1 --reps 3 --csv $d/s.csv >/dev/null || exit 1; head -1 $d/t.csv | grep -qx 't_s,goal_deg,servo_deg,servo_dps,torque_nm,current_a,kappa,paddle,fx_n,speed_mps,x_m' && test $(wc -l < $d/t.csv) -eq 601 && grep -c '^120,1,0,0,[123],4[1-4]' $d/s.csv | grep -qx 3 && test $(wc -l < $d/s.csv) -eq 7; r=$?; rm -rf $d; exit $r" $<TARGET_FILE:aalr-model>)
set_tests_properties(aalr_model_trace_csv PROPERTIES LABELS "integration")
add_test(NAME aalr_model_bad_range
  COMMAND sh -c "out=$($AALR_EMU \"$0\" sweep --amplitude 60:120 2>&1); test $? -eq 2 || exit 1; case \"$out\" in *'--amplitude 60:120: want a value or LO:HI:STEP'*) ;; *) exit 1;; esac; $AALR_EMU \"$0\" point --freq 1 2>/dev/null; test $? -eq 2" $<TARGET_FILE:aalr-model>)
set_tests_properties(aalr_model_bad_range PROPERTIES LABELS "integration")
# --param: a calibration study's knob (the 77 mm/s question), flagged in the output; bad names refused.
add_test(NAME aalr_model_param COMMAND aalr-model point --amplitude 110 --freq 1.0 --offset 20 --param kappa_recovery=0.1 --json)
set_tests_properties(aalr_model_param PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "^{\"model\":\"point\",\"params_changed\":1,[^\n]*\"speed_mm_s\":7[5-9]\\.[0-9]+,")
add_test(NAME aalr_model_param_bad
  COMMAND sh -c "out=$($AALR_EMU \"$0\" sweep --param supply_v=30 2>&1); test $? -eq 2 || exit 1; case \"$out\" in *'--param supply_v 30: want a number in [6, 16.8]'*) ;; *) exit 1;; esac; $AALR_EMU \"$0\" sweep --param nope=1 2>/dev/null; test $? -eq 2" $<TARGET_FILE:aalr-model>)
set_tests_properties(aalr_model_param_bad PROPERTIES LABELS "integration")
# aalr-dxl-sim's fault switches are parsed strictly: junk is a usage error (exit 2), not 0.
add_test(NAME aalr_dxl_sim_bad_number
  COMMAND sh -c "out=$($AALR_EMU \"$0\" --drop-every abc 2>&1); test $? -eq 2 || exit 1; case \"$out\" in *'--drop-every abc: want an integer in [0, 1000000]'*) ;; *) exit 1;; esac; $AALR_EMU \"$0\" --hw-error 1:0x20x 2>/dev/null; test $? -eq 2" $<TARGET_FILE:aalr-dxl-sim>)
set_tests_properties(aalr_dxl_sim_bad_number PROPERTIES LABELS "integration" TIMEOUT 60)

# Issue 13. aalr-heat is aalr-model heat under its old name: the same output byte for byte.
add_test(NAME aalr_heat_is_aalr_model_heat
  COMMAND sh -c "for a in '' '--water --soc 0.5' '--start 35 --json' '--rowing --ambient 5 --duty 0.5 --target 30' '--autotune 40'; do $AALR_EMU \"$0\" $a > /dev/null || exit 1; test \"$($AALR_EMU \"$0\" $a)\" = \"$($AALR_EMU \"$1\" heat $a)\" || { echo \"differ: $a\"; exit 1; }; done" $<TARGET_FILE:aalr-heat> $<TARGET_FILE:aalr-model>)
set_tests_properties(aalr_heat_is_aalr_model_heat PROPERTIES LABELS "integration" TIMEOUT 60)
# A tuner that cannot finish says what full power reaches in the medium and ambient given (it
# said "in 20 degC water ... 29 degC" whatever they were), on stderr, exit 1.
add_test(NAME aalr_heat_autotune_says_what_this_medium_reaches
  COMMAND sh -c "out=$($AALR_EMU \"$0\" --autotune 50 --ambient -20 --soc 0 2>&1 >/dev/null); test $? -eq 1 || exit 1; case \"$out\" in *water*) exit 1;; *'cover tops out near 28.4 degC at full power in -20 degC air') ;; *) exit 1;; esac; out=$($AALR_EMU \"$0\" --autotune 45 --water 2>&1 >/dev/null); test $? -eq 1 || exit 1; case \"$out\" in *'tops out near 25.3 degC at full power in 20 degC water') exit 0;; esac; exit 1" $<TARGET_FILE:aalr-heat>)
set_tests_properties(aalr_heat_autotune_says_what_this_medium_reaches PROPERTIES LABELS "integration" TIMEOUT 60)
# Above the melting point the gallium starts liquid (it started solid and never became "all liquid").
add_test(NAME aalr_model_heat_starts_liquid_above_the_melting_point COMMAND aalr-model heat --start 50 --target 55)
set_tests_properties(aalr_model_heat_starts_liquid_above_the_melting_point PROPERTIES LABELS "integration"
  PASS_REGULAR_EXPRESSION "\n     0     50.00     50.00     50.00    1.00\n.*\nliquid from the start, cover at 55 degC [0-9]+ s\n$")
# --body planar reaches the model: equal to the rail by the gait's symmetry, apart once the rail
# has friction (which the free body has not).
add_test(NAME aalr_model_body_planar_is_wired
  COMMAND sh -c "s() { $AALR_EMU \"$0\" point --amplitude 110 --freq 1 --json \"$@\" | sed 's/.*\"speed_mm_s\":\\([0-9.]*\\),.*/\\1/'; }; r0=$(s); p0=$(s --body planar); r1=$(s --param coulomb_n=1); p1=$(s --body planar --param coulomb_n=1); echo \"rail $r0 planar $p0; with F_c 1 N: rail $r1 planar $p1\"; test -n \"$r0\" && test \"$r0\" = \"$p0\" && test \"$p1\" = \"$p0\" && test \"$r1\" != \"$p1\"" $<TARGET_FILE:aalr-model>)
set_tests_properties(aalr_model_body_planar_is_wired PROPERTIES LABELS "integration" TIMEOUT 60)

# aalr-sim's plant without a process: heat, water, the loaded servo, the robot's files read back
# by drivers/heater's and drivers/tsens's own code, the fault commands, the wire's time.
aalr_add_test(test_sim SOURCES sim/test_sim.c LIBS sim heater tsens dxl_proto model_thermal m LABELS "unit"
              NOMALLOC TIMEOUT 120)
# aalr-sim as a process through the robot's interfaces: the bus on its link, tsens on its sensor
# files, the heater driver on its value files, its FIFO and its ground truth.
aalr_add_test(test_sim_proc SOURCES sim/test_sim_proc.c
              LIBS dxl tsens heater aalr_shm aalr_status sim m LABELS "integration;concurrent"
              TIMEOUT 120)
target_compile_definitions(test_sim_proc PRIVATE AALR_SIM="$<TARGET_FILE:aalr-sim>"
                           AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_sim_proc aalr-sim)
