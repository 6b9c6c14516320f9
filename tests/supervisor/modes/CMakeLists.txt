# The mode table walked row by row; the thermal model (test only) makes the
# melting, supercooling and freezing traces.
aalr_add_test(test_modes SOURCES test_modes.c LIBS sup_modes model_thermal m LABELS "unit" NOMALLOC)
