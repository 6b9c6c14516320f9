# models: plant models and the servo emulator. dxl_emu/ speaks DYNAMIXEL
# Protocol 2.0 through drivers/dxl's codec.
add_library(dxl_emu STATIC dxl_emu/dxl_emu.c dxl_emu/dxl_emu_motion.c)
target_include_directories(dxl_emu PUBLIC dxl_emu)
target_link_libraries(dxl_emu PUBLIC dxl servo PRIVATE m)

add_executable(aalr-dxl-sim dxl_emu/dxl_sim_main.c dxl_emu/sim_baud.c)
target_link_libraries(aalr-dxl-sim PRIVATE dxl_emu aalr_common)

# thermal/: the VSJ heat model with the gallium phase change.
add_library(tmodel STATIC thermal/tmodel.c)
target_include_directories(tmodel PUBLIC thermal)
target_link_libraries(tmodel PRIVATE m)
add_executable(aalr-heat thermal/heat_main.c)
target_link_libraries(aalr-heat PRIVATE tmodel tautotune)

# stroke/: the rowing trajectory generator, shared by the RT servo loop and the offline tools.
add_library(stroke STATIC stroke/stroke.c)
target_include_directories(stroke PUBLIC stroke)
target_link_libraries(stroke PRIVATE m)

# servo/: XW540-T140 dynamics (profile, P loop, torque-speed line, current limit, overload).
add_library(servo STATIC servo/servo.c)
target_include_directories(servo PUBLIC servo)
target_link_libraries(servo PRIVATE m)

# tool/: aalr-model, the plant models offline (heat and stiffness now; sweep, point and force
# with the hydrodynamic model).
add_executable(aalr-model tool/model_main.c tool/model_swim.c)
target_link_libraries(aalr-model PRIVATE tmodel swim m)

# hydro/: VSPM hydrodynamics: element integrals, one arm's forces, the passive paddle.
add_library(hydro STATIC hydro/hydro.c)
target_include_directories(hydro PUBLIC hydro)
target_link_libraries(hydro PRIVATE m)

# body/: the robot on the test rail (surge with added mass, quadratic drag, friction).
add_library(body STATIC body/body.c)
target_include_directories(body PUBLIC body)
target_link_libraries(body PRIVATE m)

# swim/: the coupled robot (generator, servos, arms, paddles, body) at a fixed step.
add_library(swim STATIC swim/swim.c)
target_include_directories(swim PUBLIC swim)
target_link_libraries(swim PUBLIC stroke servo hydro body PRIVATE tmodel m)

# The models' step functions are the offline sweep's inner loop (and the simulator's): -O3 in the
# optimised builds, measured by aalr-swimbench (bench/swim).
foreach(t hydro servo stroke body swim)
  target_compile_options(${t} PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)
endforeach()
