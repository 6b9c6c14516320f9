aalr_add_test(test_dxl_packet SOURCES dxl/test_dxl_packet.c LIBS dxl_proto LABELS "unit" NOMALLOC)
aalr_add_test(test_dxl_table SOURCES dxl/test_dxl_table.c LIBS dxl_proto m LABELS "unit")
aalr_add_test(test_dxl_link SOURCES dxl/test_dxl_link.c LIBS dxl LABELS "unit")
# Bad arguments to every bus call: nothing reaches a pty this test holds the other end of.
aalr_add_test(test_dxl_bus_args SOURCES dxl/test_dxl_bus_args.c LIBS dxl aalr_common LABELS "unit")
# The bus against a scripted hostile servo on a pty (a thread answers from the master side).
aalr_add_test(test_dxl_bus_hostile SOURCES dxl/test_dxl_bus_hostile.c LIBS dxl aalr_common
              LABELS "integration;concurrent" TIMEOUT 120)

# The bus against aalr-dxl-sim on a real pty.
aalr_add_test(test_dxl_bus SOURCES dxl/test_dxl_bus.c LIBS dxl LABELS "integration" TIMEOUT 120)
target_compile_definitions(test_dxl_bus PRIVATE AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>")
add_dependencies(test_dxl_bus aalr-dxl-sim)
# The no-allocation proof of the bus's [rt] calls, against aalr-dxl-sim.
aalr_add_test(test_dxl_bus_rt SOURCES dxl/test_dxl_bus_rt.c LIBS dxl LABELS "integration" TIMEOUT 120
              NOMALLOC)
target_compile_definitions(test_dxl_bus_rt PRIVATE AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>")
add_dependencies(test_dxl_bus_rt aalr-dxl-sim)
# The Bus Watchdog calls against aalr-dxl-sim (and their no-allocation proof).
aalr_add_test(test_dxl_watchdog SOURCES dxl/test_dxl_watchdog.c LIBS dxl LABELS "integration"
              TIMEOUT 120 NOMALLOC)
target_compile_definitions(test_dxl_watchdog PRIVATE AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>")
add_dependencies(test_dxl_watchdog aalr-dxl-sim)
aalr_add_test(test_dxl_tool SOURCES dxl/test_dxl_tool.c LABELS "integration" TIMEOUT 120)
target_compile_definitions(test_dxl_tool PRIVATE AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>"
                           AALR_DXL_TOOL="$<TARGET_FILE:aalr-dxl>")
add_dependencies(test_dxl_tool aalr-dxl-sim aalr-dxl)

aalr_add_test(test_tsens SOURCES tsens/test_tsens.c LIBS tsens m LABELS "unit;concurrent" NOMALLOC TIMEOUT 120)
aalr_add_test(test_heater SOURCES heater/test_heater.c LIBS heater LABELS "unit" NOMALLOC)

# A split read's late replies scripted byte for byte on a pty this test holds (no thread).
aalr_add_test(test_dxl_bus_late SOURCES dxl/test_dxl_bus_late.c LIBS dxl aalr_common
              LABELS "integration" TIMEOUT 60)
aalr_add_test(test_dxl_bus_split SOURCES dxl/test_dxl_bus_split.c LIBS dxl aalr_common
              LABELS "integration" TIMEOUT 120)
target_compile_definitions(test_dxl_bus_split PRIVATE AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>")
add_dependencies(test_dxl_bus_split aalr-dxl-sim)
