# Tests of the hardware paths, run inside the test VM by `make test-vm` (tools/vm/): they need
# a USB serial adapter, a GPIO chip and a PREEMPT_RT kernel, so ctest does not run them here.
foreach(t dxl heater rt rtapp)
  add_executable(test_vm_${t} test_vm_${t}.c)
  target_link_libraries(test_vm_${t} PRIVATE PkgConfig::CMOCKA Threads::Threads)
  set_target_properties(test_vm_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/vm)
endforeach()
target_link_libraries(test_vm_dxl PRIVATE dxl)
target_link_libraries(test_vm_heater PRIVATE heater PkgConfig::GPIOD)
target_link_libraries(test_vm_rt PRIVATE aalr_rt)
# aalr-rt's parts on the adapter found by USB id and on gpio-sim lines, then the process
# itself (run.sh puts bin/aalr-rt on the payload).
target_link_libraries(test_vm_rtapp PRIVATE aalr_rtapp aalr_client dxl)
target_include_directories(test_vm_rtapp PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
add_dependencies(test_vm_rtapp aalr-rt)
