aalr_add_test(test_ring SOURCES ring/test_ring.c LIBS aalr_ring aalr_seq
              LABELS "unit" NOMALLOC)
target_include_directories(test_ring PRIVATE ${PROJECT_SOURCE_DIR}/shm/ring)

aalr_add_test(test_ring_threads SOURCES ring/test_ring_threads.c
              LIBS aalr_ring aalr_seq LABELS "unit;concurrent")

aalr_add_test(test_status SOURCES status/test_status.c LIBS aalr_status
              LABELS "unit;concurrent" NOMALLOC)

aalr_add_test(test_seq SOURCES seq/test_seq.c LIBS aalr_seq LABELS "unit" NOMALLOC)

aalr_add_test(test_shm SOURCES region/test_shm.c LIBS aalr_shm rt
              LABELS "unit")

# Two processes (fork/exec of this same binary) over a real segment.
aalr_add_test(test_shm_ipc SOURCES ipc/test_shm_ipc.c
              LIBS aalr_shm aalr_ring aalr_status aalr_seq rt
              LABELS "integration;concurrent" TIMEOUT 120)

aalr_add_test(test_aalr_abi SOURCES abi/test_aalr_abi.c
              LIBS aalr_abi aalr_shm aalr_ring aalr_status rt LABELS "unit")

# The segment's other side (shm/client), against a segment made as aalr-rt makes it.
aalr_add_test(test_aalr_client SOURCES client/test_aalr_client.c LIBS aalr_client rt
              LABELS "unit")
