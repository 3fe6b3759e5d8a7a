# The bench programs' command lines: --help lists the options and runs nothing; an unknown option or a bad
# number stops the program with a message naming it, before any scene runs.
set(CHECK_FAILS ${PROJECT_SOURCE_DIR}/tests/regression/check_fails.sh)
set(bench_programs paper sweep scaling stiffness threads contacts cracks goals)
if(TARGET cleave-bench-fracture)
  list(APPEND bench_programs fracture)
endif()
set(bench_cli_tests)
foreach(prog ${bench_programs})
  if(TARGET cleave-bench-${prog})
    add_test(NAME bench_${prog}_help COMMAND cleave-bench-${prog} --help)
    set_tests_properties(bench_${prog}_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: .*cleave-bench-${prog}.*options:")
    add_test(NAME bench_${prog}_refuses_unknown_option
      COMMAND ${CHECK_FAILS} 2 "unknown option '--bogus'" $<TARGET_FILE:cleave-bench-${prog}> --bogus)
    list(APPEND bench_cli_tests bench_${prog}_help bench_${prog}_refuses_unknown_option)
  endif()
endforeach()
if(TARGET cleave-bench-fracture)
  add_test(NAME bench_fracture_refuses_bad_number
    COMMAND ${CHECK_FAILS} 2 "option --frames needs a whole number from 0 to 1e9, not 'ten'"
      $<TARGET_FILE:cleave-bench-fracture> --frames ten)
  add_test(NAME bench_fracture_refuses_missing_value
    COMMAND ${CHECK_FAILS} 2 "option --out needs a value" $<TARGET_FILE:cleave-bench-fracture> --out)
  add_test(NAME bench_fracture_refuses_unknown_scene
    COMMAND ${CHECK_FAILS} 2 "--only shater names no scene; the scenes are: .*shatter"
      $<TARGET_FILE:cleave-bench-fracture> --only shater)
  list(APPEND bench_cli_tests bench_fracture_refuses_bad_number bench_fracture_refuses_missing_value
    bench_fracture_refuses_unknown_scene)
endif()
set_tests_properties(${bench_cli_tests} PROPERTIES LABELS bench TIMEOUT 60)
