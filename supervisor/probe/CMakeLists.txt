# probe: the stiffness probe, stepped from the supervisor's loop; pure, I/O-free.
add_library(sup_probe STATIC sup_probe.c)
target_include_directories(sup_probe PUBLIC .)
target_link_libraries(sup_probe PUBLIC aalr_abi sup_modes PRIVATE aalr_common m)
