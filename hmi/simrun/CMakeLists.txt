add_library(aalr_hmi_simrun STATIC simrun.c simrun_child.c simrun_trial.c simrun_world.c)
target_include_directories(aalr_hmi_simrun PUBLIC .)
target_link_libraries(aalr_hmi_simrun PRIVATE sup_socket aalr_common aalr_conf m)
# config/ and experiments/ of the tree aalr was built from (an installed aalr
# finds them under share/aalr/ instead)
target_compile_definitions(aalr_hmi_simrun PRIVATE AALR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
