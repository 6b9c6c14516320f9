pkg_check_modules(CK REQUIRED IMPORTED_TARGET ck)

add_executable(aalr-ringbench ring/ring_bench.c)
target_link_libraries(aalr-ringbench PRIVATE aalr_ring aalr_shm PkgConfig::CK
                      Threads::Threads rt m)
