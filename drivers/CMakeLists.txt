# drivers: what talks to hardware. dxl/ is DYNAMIXEL Protocol 2.0 (the codec
# now; the link, bus and control table join it).
add_library(dxl STATIC dxl/dxl_packet.c dxl/dxl_table.c)
target_include_directories(dxl PUBLIC dxl)
target_link_libraries(dxl PRIVATE m)
