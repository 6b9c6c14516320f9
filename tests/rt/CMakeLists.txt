aalr_add_test(test_rt_time SOURCES task/test_rt_time.c LIBS aalr_rt LABELS "unit")
target_include_directories(test_rt_time PRIVATE ${PROJECT_SOURCE_DIR}/rt/task)

aalr_add_test(test_rt_stats SOURCES task/test_rt_stats.c LIBS aalr_rt LABELS "unit")
target_include_directories(test_rt_stats PRIVATE ${PROJECT_SOURCE_DIR}/rt/task)

# Real SCHED_FIFO runs (skip without the privilege); the stats are read from
# another thread while the RT thread writes them.
aalr_add_test(test_rt_task SOURCES task/test_rt_task.c LIBS aalr_rt
              LABELS "unit;concurrent")
# Its SCHED_FIFO busy steps would steal the CPU from tests running beside it.
set_tests_properties(test_rt_task PROPERTIES RUN_SERIAL TRUE)

aalr_add_test(test_tpid SOURCES thermal/test_tpid.c LIBS tpid m LABELS "unit")
aalr_add_test(test_tsafe SOURCES thermal/test_tsafe.c LIBS tsafe LABELS "unit")
aalr_add_test(test_thermal_loop SOURCES thermal/test_thermal_loop.c
              LIBS tpid tsafe tmodel m LABELS "integration")
aalr_add_test(test_tautotune SOURCES thermal/test_tautotune.c LIBS tautotune tpid tmodel m
              LABELS "integration")
