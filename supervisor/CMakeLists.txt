# supervisor: the non-RT half (issue 15). One line per part, each in its folder.
add_subdirectory(script)
