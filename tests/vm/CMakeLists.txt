# Tests of the hardware paths, run inside the test VM by `make test-vm` (tools/vm/): they need
# a USB serial adapter, a GPIO chip and a PREEMPT_RT kernel, so ctest does not run them here.
foreach(t dxl heater rt)
  add_executable(test_vm_${t} test_vm_${t}.c)
  target_link_libraries(test_vm_${t} PRIVATE PkgConfig::CMOCKA Threads::Threads)
  set_target_properties(test_vm_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/vm)
endforeach()
target_link_libraries(test_vm_dxl PRIVATE dxl)
target_link_libraries(test_vm_heater PRIVATE heater PkgConfig::GPIOD)
target_link_libraries(test_vm_rt PRIVATE aalr_rt)
