# libFuzzer targets: clang only (make fuzz configures build-fuzz with it).
# fuzz_dxl_frames: the round trip of frames built from the fuzzer's bytes.
foreach(t fuzz_dxl_parser fuzz_dxl_frames fuzz_dxl_emu)
  add_executable(${t} ${t}.c)
  target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_dxl_parser PRIVATE dxl_proto)
target_link_libraries(fuzz_dxl_frames PRIVATE dxl_proto)
target_link_libraries(fuzz_dxl_emu PRIVATE dxl_emu)
