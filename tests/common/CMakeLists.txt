aalr_add_test(test_aalr_cli SOURCES test_aalr_cli.c LIBS aalr_common LABELS "unit")

# The configuration file: the example files of config/ load (so `make test` checks them),
# every bad line is refused with its FILE:LINE, print loads back equal. aalr_ctl only to
# compare the defaults with tsafe's and the envelope's.
aalr_add_test(test_aalr_conf SOURCES conf/test_aalr_conf.c LIBS aalr_conf aalr_ctl PkgConfig::INIH
              LABELS "unit")
target_compile_definitions(test_aalr_conf PRIVATE AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
