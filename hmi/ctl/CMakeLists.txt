add_library(aalr_hmi_ctl STATIC ctl.c)
target_include_directories(aalr_hmi_ctl PUBLIC .)
target_link_libraries(aalr_hmi_ctl PRIVATE aalr_common)
