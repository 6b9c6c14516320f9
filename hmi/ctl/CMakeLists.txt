# ctl/: the control-socket commands (status mode row stop heat run abort reset estop log
# trials runs): supervisor/socket's client, common/conf for the socket's path.
add_library(aalr_hmi_ctl STATIC ctl.c ctl_conn.c ctl_cmd.c ctl_show.c ctl_trials.c)
target_include_directories(aalr_hmi_ctl PUBLIC .)
target_link_libraries(aalr_hmi_ctl PRIVATE sup_socket aalr_conf aalr_common m)
