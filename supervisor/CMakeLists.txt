# supervisor: the non-RT half (modes, script, logger, socket, aalr-supervisor).
# It links shm's ABI and models, never rt/ or drivers/. One line per part.
# Debian's libjansson (meta.json, the control socket, their tests): found once, for all.
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET GLOBAL jansson)
add_subdirectory(modes)
add_subdirectory(script)
add_subdirectory(probe)
add_subdirectory(logger)
add_subdirectory(socket)
add_subdirectory(app)
