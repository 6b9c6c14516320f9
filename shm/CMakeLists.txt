# shm: everything that crosses the process boundary. No dependency on other
# aalr modules; rt, supervisor and hmi depend on it.
add_library(aalr_cpu INTERFACE)
target_include_directories(aalr_cpu INTERFACE cpu)

add_library(aalr_ring STATIC ring/ring.c)
target_include_directories(aalr_ring PUBLIC ring)
target_link_libraries(aalr_ring PUBLIC aalr_cpu)

add_library(aalr_status STATIC status/status.c)
target_include_directories(aalr_status PUBLIC status)
target_link_libraries(aalr_status PRIVATE aalr_cpu)

add_library(aalr_seq STATIC seq/seq.c)
target_include_directories(aalr_seq PUBLIC seq)

add_library(aalr_shm STATIC region/shm.c)
target_include_directories(aalr_shm PUBLIC region)
target_link_libraries(aalr_shm PRIVATE rt)
