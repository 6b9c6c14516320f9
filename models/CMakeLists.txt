# models: the plant, pure maths (thermal, hydro, xw540, body, swim), the servo's firmware
# emulated (dxl_emu), and the programs on them. They depend on rt/ctl (a simulation runs the
# controller's own trajectory and laws), drivers/dxl's codec and common; nothing in rt/ or
# drivers/ links a model.

# thermal/: the VSJ heat model with the gallium phase change.
add_library(model_thermal STATIC thermal/tmodel.c)
target_include_directories(model_thermal PUBLIC thermal)
target_link_libraries(model_thermal PRIVATE m)

# hydro/: VSPM hydrodynamics: element integrals, one arm's forces, the passive paddle.
add_library(model_hydro STATIC hydro/hydro.c)
target_include_directories(model_hydro PUBLIC hydro)
target_link_libraries(model_hydro PRIVATE m)

# xw540/: XW540-T140 dynamics (profile, P loop, torque-speed line, current limit, overload).
add_library(model_xw540 STATIC xw540/xw540.c)
target_include_directories(model_xw540 PUBLIC xw540)
target_link_libraries(model_xw540 PRIVATE m)

# body/: the robot on the test rail (surge with added mass, quadratic drag, friction).
add_library(model_body STATIC body/body.c)
target_include_directories(model_body PUBLIC body)
target_link_libraries(model_body PRIVATE m)

# swim/: the coupled robot (the controller's stroke generator, servos, arms, paddles, body).
add_library(model_swim STATIC swim/swim.c)
target_include_directories(model_swim PUBLIC swim)
target_link_libraries(model_swim PUBLIC aalr_ctl model_xw540 model_hydro model_body
                      PRIVATE model_thermal m)

# The models' step functions are the offline sweep's inner loop (and the simulator's): -O3 in the
# optimised builds, measured by aalr-swimbench (bench/swim).
foreach(t model_hydro model_xw540 model_body model_swim)
  target_compile_options(${t} PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)
endforeach()

# dxl_emu/: the servo's firmware (control table, access rules, faults) over dxl_proto's codec,
# moving by the xw540 model; aalr-dxl-sim serves it on a pty.
add_library(dxl_emu STATIC dxl_emu/dxl_emu.c dxl_emu/dxl_emu_motion.c)
target_include_directories(dxl_emu PUBLIC dxl_emu)
target_link_libraries(dxl_emu PUBLIC dxl_proto PRIVATE model_xw540 m)

add_executable(aalr-dxl-sim dxl_emu/dxl_sim_main.c)
target_link_libraries(aalr-dxl-sim PRIVATE dxl_emu aalr_common)

# tool/: aalr-heat and aalr-model, the plant models offline.
# aalr-heat is aalr-model heat under its old name: the same code (model_heat.c), its own main.
add_executable(aalr-heat tool/heat_main.c tool/model_heat.c tool/model_args.c)
target_link_libraries(aalr-heat PRIVATE model_thermal aalr_ctl aalr_common)
add_executable(aalr-model tool/model_main.c tool/model_heat.c tool/model_swim.c tool/model_args.c)
target_link_libraries(aalr-model PRIVATE model_thermal model_swim aalr_ctl aalr_common m)

# sim/: the plant aalr-sim runs (emulated servos loaded by the water, the body, the joints'
# heat, the robot's files), testable without processes; aalr-sim serves it in real time.
add_library(sim STATIC sim/sim_plant.c sim/sim_files.c sim/sim_cmd.c sim/sim_wire.c)
target_include_directories(sim PUBLIC sim)
target_link_libraries(sim PUBLIC dxl_emu PRIVATE model_swim model_thermal aalr_common m)

add_executable(aalr-sim sim/sim_main.c sim/sim_loop.c sim/sim_conf.c)
target_link_libraries(aalr-sim PRIVATE sim aalr_conf aalr_shm aalr_status aalr_common
                      Threads::Threads m)
