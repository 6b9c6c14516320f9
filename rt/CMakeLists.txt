# rt: the real-time side.
#   ctl/   control laws (stroke generator, heater PID, heater safety, autotune, envelope):
#          pure and OS-free, [rt], no library beyond libm. The controller runs them; the
#          plant models and the supervisor may too. Nothing in rt/ links models/.
#   task/  the periodic SCHED_FIFO task and the process setup before it.
add_library(aalr_ctl STATIC ctl/stroke.c ctl/tpid.c ctl/tsafe.c ctl/tobserve.c ctl/tautotune.c
            ctl/envelope.c)
target_include_directories(aalr_ctl PUBLIC ctl)
target_link_libraries(aalr_ctl PRIVATE m)
# The stroke generator is also the offline sweep's inner loop (bench/swim measures it).
target_compile_options(aalr_ctl PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)

set(AALR_RT_BACKEND "posix" CACHE STRING
    "OS backend of the RT task: posix (PREEMPT_RT or stock); cobalt/evl would be further files")
set_property(CACHE AALR_RT_BACKEND PROPERTY STRINGS posix)

add_library(aalr_rt STATIC
  task/rt_process.c task/rt_task.c task/rt_time.c task/rt_stats.c task/rt_sysinfo.c
  task/rt_os_${AALR_RT_BACKEND}.c)
target_include_directories(aalr_rt PUBLIC task)
target_link_libraries(aalr_rt PUBLIC Threads::Threads PRIVATE aalr_common)

# ctrl/  the controller's step as a pure core (no I/O): aalr-rt gathers a cycle's
#        inputs, calls it, and carries out its outputs. It links no plant model; it
#        takes from drivers only the protocol's units (dxl_proto) and tsens's codes.
add_library(aalr_ctrl STATIC ctrl/ctrl_core.c ctrl/ctrl_setpoint.c ctrl/ctrl_motion.c
            ctrl/ctrl_thermal.c ctrl/ctrl_fmt.c)
target_include_directories(aalr_ctrl PUBLIC ctrl)
target_link_libraries(aalr_ctrl PUBLIC aalr_ctl aalr_abi PRIVATE dxl_proto tsens aalr_common m)

# app/  aalr-rt: the process that drives ctrl's core with the bus, the heaters, the
#       sensors, the rt task and the /aalr segment (links no plant model). The parts are a
#       library so the cycle's no-allocation proof can run it over a pty bus.
add_library(aalr_rtapp STATIC app/app_conf.c app/app_bringup.c app/app_cycle.c
            app/app_status.c)
target_include_directories(aalr_rtapp PUBLIC app)
target_link_libraries(aalr_rtapp PUBLIC aalr_ctrl aalr_conf aalr_rt aalr_client dxl heater tsens
                      PRIVATE aalr_common m)
add_executable(aalr-rt app/main.c)
target_link_libraries(aalr-rt PRIVATE aalr_rtapp aalr_common)
