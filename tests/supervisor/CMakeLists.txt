# supervisor: one line per part.
add_subdirectory(modes)
add_subdirectory(script)
add_subdirectory(probe)
add_subdirectory(logger)
add_subdirectory(socket)
add_subdirectory(app)
