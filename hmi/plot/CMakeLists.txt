add_library(aalr_hmi_plot STATIC plot.c)
target_include_directories(aalr_hmi_plot PUBLIC .)
target_link_libraries(aalr_hmi_plot PRIVATE aalr_common)
