# config/: the install (programs, example configs, docs, the udev rule, the systemd units)
# into a temporary root, systemd-analyze verify on the units there, and the units against
# config/aalr.ini. Needs every program built (ctest after the build).
add_test(NAME test_install
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR})
set_tests_properties(test_install PROPERTIES LABELS "integration" TIMEOUT 180
                     SKIP_RETURN_CODE 77)
