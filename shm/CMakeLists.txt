# shm: everything that crosses the process boundary. Depends on common only;
# rt/ctrl, the supervisor and the HMI depend on it.
add_library(aalr_ring STATIC ring/ring.c)
target_include_directories(aalr_ring PUBLIC ring)
# aalr_ring.h's inline fast path uses aalr_cpu.h.
target_link_libraries(aalr_ring PUBLIC aalr_common)

add_library(aalr_status STATIC status/status.c)
target_include_directories(aalr_status PUBLIC status)
target_link_libraries(aalr_status PRIVATE aalr_common)

add_library(aalr_seq STATIC seq/seq.c)
target_include_directories(aalr_seq PUBLIC seq)

add_library(aalr_shm STATIC region/shm.c region/shm_sock.c)
target_include_directories(aalr_shm PUBLIC region)
target_link_libraries(aalr_shm PRIVATE aalr_common rt)

# abi: the records and regions of the /aalr segment (aalr_abi.h), the one
# header the supervisor, the HMI and aalr-rt share.
# abi_layout.c: the format pinned field by field, compiled by every build (arm64 too).
add_library(aalr_abi STATIC abi/abi.c abi/abi_layout.c)
target_include_directories(aalr_abi PUBLIC abi)
target_link_libraries(aalr_abi PUBLIC aalr_shm PRIVATE aalr_ring aalr_status)

# client: the other side of aalr-rt's segment (attach, setpoints, events,
# telemetry, lease, status) for the supervisor, the HMI and tests; aalr-rt
# formats its segment with it. shm only.
add_library(aalr_client STATIC client/client.c)
target_include_directories(aalr_client PUBLIC client)
target_link_libraries(aalr_client PUBLIC aalr_abi aalr_shm aalr_ring aalr_status
                      PRIVATE aalr_common rt)
