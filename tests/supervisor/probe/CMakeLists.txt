# The stiffness probe on synthetic status sequences (a fake RT side over clamped servos).
aalr_add_test(test_probe SOURCES test_probe.c LIBS sup_probe m LABELS "unit" NOMALLOC)
