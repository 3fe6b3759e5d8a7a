# The Markdown in README.md and docs/: every relative link and image resolves inside the repository,
# no mention of files outside it, README.md at most 10,240 bytes.
add_test(NAME docs_links_resolve COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_links.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_links_resolve PROPERTIES LABELS docs)
