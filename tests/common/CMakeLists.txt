aalr_add_test(test_aalr_cli SOURCES test_aalr_cli.c LIBS aalr_common LABELS "unit")

# The configuration file: the example files of config/ load (so `make test` checks them),
# every bad line is refused with its FILE:LINE, print loads back equal. aalr_ctl only to
# compare the defaults with tsafe's and the envelope's.
aalr_add_test(test_aalr_conf SOURCES conf/test_aalr_conf.c LIBS aalr_conf aalr_ctl PkgConfig::INIH
              LABELS "unit")
target_compile_definitions(test_aalr_conf PRIVATE AALR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# docs/config.md is what aalr-conf-reference writes from the key table today: a key added,
# renamed or given another range or default without `make config-reference` fails here.
add_test(NAME conf_reference
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/conf/check_reference.sh
                 $<TARGET_FILE:aalr-conf-reference> ${PROJECT_SOURCE_DIR}/docs/config.md)
set_tests_properties(conf_reference PROPERTIES LABELS "docs" TIMEOUT 60)
