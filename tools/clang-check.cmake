# The clang pass of `make test` (ctest clang_reserved_identifiers): every C file of the
# build, as compile_commands.json gives it, through clang -fsyntax-only with the checks
# gcc lacks. C11 7.1.3 reserves identifiers that begin with an underscore and a capital
# or a second underscore, and all that begin with an underscore at file scope; internal
# names take the module's prefix and a double underscore instead (aalr_ring__own).
#   cmake -DBUILD_DIR=build [-DCLANG=clang] -P tools/clang-check.cmake
if(NOT BUILD_DIR)
  message(FATAL_ERROR "clang-check: -DBUILD_DIR=<build tree> is required")
endif()
if(NOT CLANG)
  set(CLANG clang)
endif()
file(READ "${BUILD_DIR}/compile_commands.json" db)
string(JSON n LENGTH "${db}")
math(EXPR last "${n} - 1")
set(checked 0)
set(failed 0)
foreach(i RANGE ${last})
  string(JSON dir GET "${db}" ${i} directory)
  string(JSON cmd GET "${db}" ${i} command)
  string(JSON src GET "${db}" ${i} file)
  separate_arguments(args UNIX_COMMAND "${cmd}")
  list(POP_FRONT args)  # the compiler
  # Drop the output and compile-only flags; -fsyntax-only writes nothing.
  set(keep "")
  set(skip FALSE)
  foreach(a IN LISTS args)
    if(skip)
      set(skip FALSE)
    elseif(a STREQUAL "-o")
      set(skip TRUE)
    elseif(NOT a STREQUAL "-c")
      list(APPEND keep "${a}")
    endif()
  endforeach()
  execute_process(COMMAND ${CLANG} -fsyntax-only -Wreserved-identifier
                          -Wreserved-macro-identifier -Werror ${keep}
                  WORKING_DIRECTORY "${dir}" RESULT_VARIABLE rc
                  OUTPUT_VARIABLE out ERROR_VARIABLE out)
  math(EXPR checked "${checked} + 1")
  if(NOT rc EQUAL 0)
    math(EXPR failed "${failed} + 1")
    message("${out}")
  endif()
endforeach()
if(failed GREATER 0)
  message(FATAL_ERROR "clang-check: ${failed} of ${checked} files fail")
endif()
message("clang-check: ${checked} files, no reserved identifiers")
