# The control socket against its own server thread and forked clients (one uid outside the group).
aalr_add_test(test_socket SOURCES test_socket.c LIBS sup_socket LABELS "unit;concurrent" TIMEOUT 120)
