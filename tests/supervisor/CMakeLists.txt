# supervisor: one line per part.
add_subdirectory(modes)
add_subdirectory(script)
add_subdirectory(logger)
add_subdirectory(app)
