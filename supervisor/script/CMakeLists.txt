# script/: experiment scripts in sandboxed Lua 5.4, run in a child process; the robot behind
# the host callbacks of sup_script.h. No rt/: the host checks strokes against the envelope.
pkg_check_modules(LUA54 REQUIRED IMPORTED_TARGET GLOBAL lua5.4)
add_library(sup_script STATIC script.c script_child.c script_sandbox.c script_api.c script_check.c)
target_include_directories(sup_script PUBLIC .)
target_link_libraries(sup_script PRIVATE PkgConfig::LUA54 aalr_common m)
