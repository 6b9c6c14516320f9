# rt: the real-time side. task/ is the periodic SCHED_FIFO task.
set(AALR_RT_BACKEND "posix" CACHE STRING
    "OS backend of the RT task: posix (PREEMPT_RT or stock); cobalt/evl would be further files")
set_property(CACHE AALR_RT_BACKEND PROPERTY STRINGS posix)

add_library(aalr_rt STATIC
  task/rt_task.c task/rt_time.c task/rt_stats.c task/rt_sysinfo.c
  task/rt_os_${AALR_RT_BACKEND}.c)
target_include_directories(aalr_rt PUBLIC task)
target_link_libraries(aalr_rt PUBLIC Threads::Threads PRIVATE aalr_common)

# thermal/: the heater zones' PID and time-proportioning (pure, allocation-free).
add_library(tpid STATIC thermal/tpid.c)
target_include_directories(tpid PUBLIC thermal)

add_library(tsafe STATIC thermal/tsafe.c)
target_include_directories(tsafe PUBLIC thermal)
target_link_libraries(tsafe PRIVATE m)
add_library(tautotune STATIC thermal/tautotune.c)
target_include_directories(tautotune PUBLIC thermal)
target_link_libraries(tautotune PUBLIC tpid PRIVATE m)
