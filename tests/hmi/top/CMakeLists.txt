# tests of hmi/top
# The model of the screen (and the notifications' lines), without a terminal.
aalr_add_test(test_top_model SOURCES test_top_model.c
              LIBS aalr_hmi_top sup_socket PkgConfig::JANSSON LABELS "unit" NOMALLOC)
# aalr top in a detached tmux session against aalr-sim, aalr-rt and aalr-supervisor
# (test_sup_proc's fixture): the mode, a counter moving, resizes, q and SIGTERM giving the
# terminal back. Skips when tmux is absent (tools/debian-packages.txt lists it).
find_program(AALR_TMUX tmux)
if(NOT AALR_TMUX)
  set(AALR_TMUX /usr/bin/tmux)
endif()
aalr_add_test(test_top_proc SOURCES test_top_proc.c LIBS dxl
              LABELS "integration" TIMEOUT 180)
target_compile_definitions(test_top_proc PRIVATE AALR_BIN="$<TARGET_FILE:aalr>"
                           TMUX_BIN="${AALR_TMUX}"
                           AALR_RT="$<TARGET_FILE:aalr-rt>"
                           AALR_SIM="$<TARGET_FILE:aalr-sim>"
                           AALR_SUPERVISOR="$<TARGET_FILE:aalr-supervisor>"
                           AALR_DXL_SIM="$<TARGET_FILE:aalr-dxl-sim>"
                           AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_top_proc aalr aalr-rt aalr-sim aalr-supervisor)
target_include_directories(test_top_proc PRIVATE ${PROJECT_SOURCE_DIR}/tests/rt/app)
