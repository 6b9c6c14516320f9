# drivers: what talks to hardware.
# dxl/: DYNAMIXEL Protocol 2.0. dxl_proto is the codec and the XW540 control table (no I/O,
# no library: the emulator and the fuzzers use it alone); dxl is the link and the bus on it.
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)

add_library(dxl_proto STATIC dxl/dxl_packet.c dxl/dxl_table.c)
target_include_directories(dxl_proto PUBLIC dxl)
target_link_libraries(dxl_proto PRIVATE m)

add_library(dxl STATIC dxl/dxl_bus.c dxl/dxl_link.c)
target_include_directories(dxl PUBLIC dxl)
target_link_libraries(dxl PUBLIC dxl_proto PRIVATE aalr_common PkgConfig::SERIALPORT m)

add_executable(aalr-dxl dxl/tool/dxl_tool.c)
target_link_libraries(aalr-dxl PRIVATE dxl aalr_common m)

# tsens: sysfs temperature sensors, read in a non-RT thread.
add_library(tsens STATIC tsens/tsens.c tsens/tsens_reader.c)
target_include_directories(tsens PUBLIC tsens)
target_link_libraries(tsens PUBLIC Threads::Threads PRIVATE aalr_common m)

# heater: the joint heater's GPIO line (libgpiod v1) or a value file.
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET GLOBAL libgpiod)
add_library(heater STATIC heater/heater.c)
target_include_directories(heater PUBLIC heater)
target_link_libraries(heater PRIVATE aalr_common PkgConfig::GPIOD)
