# The documentation stays inside the clone: every relative link and file path in README.md
# and docs/*.md exists, and nothing names the notes outside the project (../shared).
add_test(NAME docs_links COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_links.sh ${PROJECT_SOURCE_DIR})
add_test(NAME docs_links_checker
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_check_links.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_links docs_links_checker PROPERTIES LABELS "docs" TIMEOUT 60)
