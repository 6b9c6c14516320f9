# hmi/: the operator's program `aalr`. One dispatcher (aalr/) and one module per
# command family, each a static library with one public header:
#   ctl/     the control-socket commands (status, mode, row, stop, heat, run, abort,
#            reset, estop, log, trials, runs)
#   simrun/  `aalr sim`: the simulated robot's three processes, a script, the run folder
#   plot/    `aalr plot RUN_DIR`: gnuplot PNGs of a run
#   top/     `aalr top`: the live terminal view
# They talk to the stack through supervisor/socket's client and the shm ABI only.
add_subdirectory(ctl)
add_subdirectory(simrun)
add_subdirectory(plot)
add_subdirectory(top)
add_subdirectory(aalr)
