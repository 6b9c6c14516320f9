# supervisor: one line per part.
add_subdirectory(modes)
