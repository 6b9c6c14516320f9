# aalr-supervisor's parts (sup_app) without processes.
aalr_add_test(test_sup_app SOURCES test_sup_app.c LIBS sup_app aalr_conf LABELS "unit")
