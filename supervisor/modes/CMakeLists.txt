# modes: the aerial <-> aquatic mode machine, a table; pure, I/O-free.
add_library(sup_modes STATIC modes.c modes_table.c)
target_include_directories(sup_modes PUBLIC .)
target_link_libraries(sup_modes PUBLIC aalr_abi PRIVATE aalr_common m)
