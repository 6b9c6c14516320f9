# supervisor: the non-RT half (modes, script, logger, socket, aalr-supervisor).
# It links shm's ABI and models, never rt/ or drivers/. One line per part.
add_subdirectory(modes)
add_subdirectory(script)
add_subdirectory(logger)
add_subdirectory(app)
