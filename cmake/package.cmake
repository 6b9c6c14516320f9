# What `cmake --install` puts on the robot, and the Debian package of it (make
# package-arm64: cpack -G DEB in the cross tree). The programs go to /usr/bin, the
# example configurations to /usr/share/aalr/config (examples, not conffiles: copy one
# to /etc/aalr/ and edit it), the experiment scripts to /usr/share/aalr/experiments,
# the udev rule to /usr/lib/udev/rules.d, the systemd units to /usr/lib/systemd/system
# (docs/pi5.md). tests/config/test_install.sh installs this into a temporary root and
# runs systemd-analyze verify on the units there.
include(GNUInstallDirs)

install(TARGETS aalr aalr-dxl aalr-dxl-sim aalr-heat aalr-model aalr-rt aalr-sim
                aalr-supervisor
                aalr-dxlbench aalr-jitter aalr-logbench aalr-ringbench aalr-swimbench
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES config/aalr.ini config/bench-rig.ini config/sim.ini config/README.md
        DESTINATION ${CMAKE_INSTALL_DATADIR}/aalr/config)
install(FILES config/udev/99-aalr.rules DESTINATION lib/udev/rules.d)
# The experiment scripts (aalr run /usr/share/aalr/experiments/paper-quick.lua).
install(DIRECTORY experiments/ DESTINATION ${CMAKE_INSTALL_DATADIR}/aalr/experiments
        FILES_MATCHING PATTERN "*.lua" PATTERN "README.md")
install(FILES README.md docs/rt-setup.md docs/dynamixel.md docs/models.md docs/config.md
              docs/pi5.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
# The units name the Debian package's paths (/usr/bin, /usr/share/doc/aalr); another
# prefix gets its own, written at install time, when CMAKE_INSTALL_PREFIX is the final
# one (cpack sets it to CPACK_PACKAGING_INSTALL_PREFIX only then).
foreach(unit aalr-rt.service aalr-supervisor.service)
  install(CODE "
    file(READ \"${PROJECT_SOURCE_DIR}/config/systemd/${unit}\" text)
    string(REPLACE \"/usr/bin/aalr\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_BINDIR}/aalr\" text \"\${text}\")
    string(REPLACE \"/usr/share/doc/aalr/\" \"\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DOCDIR}/\" text \"\${text}\")
    set(dir \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/lib/systemd/system\")
    message(STATUS \"Installing: \${dir}/${unit}\")
    file(MAKE_DIRECTORY \"\${dir}\")
    file(WRITE \"\${dir}/${unit}\" \"\${text}\")
    list(APPEND CMAKE_INSTALL_MANIFEST_FILES \"\${dir}/${unit}\")
  ")
endforeach()

set(CPACK_PACKAGE_NAME aalr)
set(CPACK_PACKAGE_VENDOR "aalr")
set(CPACK_PACKAGE_CONTACT "aalr maintainers <aalr@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Real-time control stack of the aerial-aquatic locomotion robot")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
# The build's own architecture, not the host's (cpack asks dpkg, which says amd64 on
# the machine that cross-builds).
if(CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
endif()
# Written by hand: dpkg-shlibdeps would need every arm64 runtime installed on the
# build host (libck0:arm64 cannot be). readelf -d of the programs: libc, libm,
# libserialport, libinih, libgpiod (aalr-rt, aalr-jitter), liburing, libjansson and
# liblua5.4 (aalr-supervisor, aalr-logbench), libncursesw6 (aalr top); adduser for the postinst's user and groups;
# aalr-jitter runs cyclictest and stress-ng when asked to.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libc6 (>= 2.36), libserialport0 (>= 0.1.1), libinih1 (>= 55), libgpiod2 (>= 1.6), liburing2 (>= 2.3), libjansson4 (>= 2.14), liblua5.4-0 (>= 5.4.4), libncursesw6 (>= 6.4), adduser")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "rt-tests, stress-ng")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_SOURCE_DIR}/tools/debian/postinst
    ${PROJECT_SOURCE_DIR}/tools/debian/prerm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
include(CPack)
