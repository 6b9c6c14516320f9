add_subdirectory(ctl)
add_subdirectory(simrun)
add_subdirectory(plot)
add_subdirectory(top)
