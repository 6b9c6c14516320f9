# socket/: the control socket, UNIX stream + JSON-RPC 2.0 lines (Debian's libjansson),
# the methods behind the caller's table; and the small client the tests and the HMI use.
add_library(sup_socket STATIC sock_open.c sock_accept.c sock_server.c sock_rpc.c sock_params.c sock_client.c)
target_include_directories(sup_socket PUBLIC .)
target_link_libraries(sup_socket PUBLIC PkgConfig::JANSSON PRIVATE aalr_common)
