# app/: aalr-supervisor, and sup_app (its parts, for the tests). Links shm/client, the
# supervisor's modules and models/swim (the predicted speed); never rt/ or drivers/.
# models/sim for sim_truth.h only (the ground truth's layout, no code).
add_library(sup_app STATIC app_conf.c app_host.c app_loop.c app_probe.c app_rpc.c
            app_rtinfo.c app_trial.c app_heat.c)
target_include_directories(sup_app PUBLIC . PRIVATE ${PROJECT_SOURCE_DIR}/models/sim)
target_link_libraries(sup_app PUBLIC sup_modes sup_probe sup_script sup_logger sup_socket aalr_conf aalr_abi model_swim model_thermal
                      PRIVATE aalr_client aalr_seq aalr_status aalr_shm aalr_common m)
add_executable(aalr-supervisor main.c)
target_link_libraries(aalr-supervisor PRIVATE sup_app aalr_common)
