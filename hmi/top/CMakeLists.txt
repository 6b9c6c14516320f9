# top/: `aalr top`, the live terminal view (ncurses, Debian libncurses-dev). The model
# of what is shown (top_model.c, and top_steal.c: the machine's steal from /proc/stat's
# text) is pure and tested without a terminal; top_sup.c is
# the supervisor's socket, top.c the terminal and aalr-rt's status block (read-only).
pkg_check_modules(NCURSES REQUIRED IMPORTED_TARGET ncursesw)
add_library(aalr_hmi_top STATIC top.c top_model.c top_steal.c top_sup.c)
target_include_directories(aalr_hmi_top PUBLIC .)
target_link_libraries(aalr_hmi_top PUBLIC aalr_abi PRIVATE aalr_client aalr_conf sup_socket
                      aalr_common PkgConfig::NCURSES)
