add_library(aalr_hmi_top STATIC top.c)
target_include_directories(aalr_hmi_top PUBLIC .)
target_link_libraries(aalr_hmi_top PRIVATE aalr_common)
