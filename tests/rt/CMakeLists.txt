aalr_add_test(test_rt_time SOURCES task/test_rt_time.c LIBS aalr_rt LABELS "unit")
target_include_directories(test_rt_time PRIVATE ${PROJECT_SOURCE_DIR}/rt/task)

aalr_add_test(test_rt_stats SOURCES task/test_rt_stats.c LIBS aalr_rt LABELS "unit")
target_include_directories(test_rt_stats PRIVATE ${PROJECT_SOURCE_DIR}/rt/task)

# Real SCHED_FIFO runs (skip without the privilege); the stats are read from
# another thread while the RT thread writes them; the loop's no-allocation proof.
aalr_add_test(test_rt_task SOURCES task/test_rt_task.c LIBS aalr_rt
              LABELS "unit;concurrent" NOMALLOC)
# Its SCHED_FIFO busy steps would steal the CPU from tests running beside it.
set_tests_properties(test_rt_task PROPERTIES RUN_SERIAL TRUE)

# The control laws alone, then on the plant models they will drive.
aalr_add_test(test_stroke SOURCES ctl/test_stroke.c LIBS aalr_ctl m LABELS "unit" NOMALLOC)
aalr_add_test(test_tpid SOURCES ctl/test_tpid.c LIBS aalr_ctl m LABELS "unit" NOMALLOC)
aalr_add_test(test_tsafe SOURCES ctl/test_tsafe.c LIBS aalr_ctl LABELS "unit" NOMALLOC)
aalr_add_test(test_tobserve SOURCES ctl/test_tobserve.c LIBS aalr_ctl model_thermal m
              LABELS "unit" NOMALLOC)
aalr_add_test(test_envelope SOURCES ctl/test_envelope.c LIBS aalr_ctl m LABELS "unit" NOMALLOC)
aalr_add_test(test_thermal_loop SOURCES ctl/test_thermal_loop.c
              LIBS aalr_ctl model_thermal m LABELS "integration")
aalr_add_test(test_tautotune SOURCES ctl/test_tautotune.c LIBS aalr_ctl model_thermal m
              LABELS "integration" NOMALLOC)
# Every heater fault at every phase in air and water on the VSJ model: the table.
aalr_add_test(test_heater_scenarios SOURCES ctl/test_heater_scenarios.c
              LIBS aalr_ctl model_thermal m LABELS "integration" TIMEOUT 120)

# The controller's step, cycle by cycle on synthetic inputs, with its no-allocation proof.
aalr_add_test(test_ctrl_core SOURCES ctrl/test_ctrl_core.c LIBS aalr_ctrl dxl_proto tsens m
              LABELS "unit" NOMALLOC)
add_subdirectory(app)
