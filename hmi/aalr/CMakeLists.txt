add_executable(aalr main.c)
target_link_libraries(aalr PRIVATE aalr_hmi_simrun aalr_hmi_ctl aalr_hmi_plot aalr_hmi_top aalr_common)
