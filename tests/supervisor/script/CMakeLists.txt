# The script library against a fake robot; each run forks the script's process.
aalr_add_test(test_script SOURCES test_script.c LIBS sup_script PkgConfig::LUA54 LABELS "unit;concurrent" TIMEOUT 120)
target_compile_definitions(test_script PRIVATE AALR_EXPERIMENTS="${PROJECT_SOURCE_DIR}/experiments")
