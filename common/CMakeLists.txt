# common: the few helpers every module shares (the error-message convention).
add_library(aalr_common STATIC aalr_err.c)
target_include_directories(aalr_common PUBLIC .)
