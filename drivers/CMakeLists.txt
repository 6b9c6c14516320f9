# drivers: what talks to hardware. dxl/ is DYNAMIXEL Protocol 2.0 (the codec
# now; the link, bus and control table join it).
pkg_check_modules(SERIALPORT REQUIRED IMPORTED_TARGET libserialport)

add_library(dxl STATIC dxl/dxl.c dxl/dxl_packet.c dxl/dxl_table.c dxl/dxl_link.c dxl/dxl_baud.c)
target_include_directories(dxl PUBLIC dxl)
target_link_libraries(dxl PRIVATE aalr_common PkgConfig::SERIALPORT m)

add_executable(aalr-dxl dxl/tool/dxl_tool.c)
target_link_libraries(aalr-dxl PRIVATE dxl m)

# tsens: sysfs temperature sensors, read in a non-RT thread.
add_library(tsens STATIC tsens/tsens.c tsens/tsens_reader.c)
target_include_directories(tsens PUBLIC tsens)
target_link_libraries(tsens PUBLIC Threads::Threads PRIVATE aalr_common m)

# heater: the joint heater's GPIO line (libgpiod v1) or a value file.
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET GLOBAL libgpiod)
add_library(heater STATIC heater/heater.c)
target_include_directories(heater PUBLIC heater)
target_link_libraries(heater PRIVATE aalr_common PkgConfig::GPIOD)
