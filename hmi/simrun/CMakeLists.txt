add_library(aalr_hmi_simrun STATIC simrun.c)
target_include_directories(aalr_hmi_simrun PUBLIC .)
target_link_libraries(aalr_hmi_simrun PRIVATE aalr_common)
