# The Markdown in README.md and docs/: every relative link and image resolves inside the repository,
# no mention of files outside it, README.md at most 10,240 bytes.
add_test(NAME docs_links_resolve COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_links.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_links_resolve PROPERTIES LABELS docs)

# The comments of the headers under core/include, plugin/include and core/src quote no measured timings,
# speed-ups or "measured" figures (those go to docs/ and bench/results/), and no core public header
# includes <thread>, <mutex> or <condition_variable>.
add_test(NAME headers_quote_no_timings COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_headers.py ${PROJECT_SOURCE_DIR})
set_tests_properties(headers_quote_no_timings PROPERTIES LABELS docs)
