# libFuzzer targets, one per hostile-input reader (built with -DCLEAVE_FUZZ=ON and clang; see scripts/fuzz).
# The readers themselves are in cleave_core, which gets coverage instrumentation (fuzzer-no-link) here so
# the fuzzer can see inside them; ASan+UBSan come from CLEAVE_SANITIZE, which scripts/fuzz turns on too.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CLEAVE_FUZZ needs clang (libFuzzer), e.g. -DCMAKE_CXX_COMPILER=clang++-14")
endif()

target_compile_options(cleave_core PRIVATE -fsanitize=fuzzer-no-link)

set(CLEAVE_FUZZ_TARGETS tetgen gmsh medit vtu obj snapshot)
foreach(t ${CLEAVE_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE cleave::core)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer ${CLEAVE_WARNINGS})
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE cleave::core)
target_compile_options(fuzz_make_seeds PRIVATE ${CLEAVE_WARNINGS})

# The cleave-run scene parser (demos/run), when present: built from its sources, as cleave-run is an
# executable, with the one plugin source it needs (coupling settings validation, no Bullet).
find_package(nlohmann_json 3 QUIET)
set(CLEAVE_SCENE_PARSER ${PROJECT_SOURCE_DIR}/demos/run/scene_parser.cpp)
if(nlohmann_json_FOUND AND EXISTS ${CLEAVE_SCENE_PARSER})
  add_executable(fuzz_scene fuzz_scene.cpp ${CLEAVE_SCENE_PARSER} ${PROJECT_SOURCE_DIR}/demos/run/json_reader.cpp
    ${PROJECT_SOURCE_DIR}/plugin/src/coupling_settings.cpp)
  target_include_directories(fuzz_scene PRIVATE ${PROJECT_SOURCE_DIR}/demos/run ${PROJECT_SOURCE_DIR}/plugin/include)
  target_link_libraries(fuzz_scene PRIVATE cleave::core nlohmann_json::nlohmann_json)
  target_compile_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_scene PRIVATE -fsanitize=fuzzer)
  list(APPEND CLEAVE_FUZZ_TARGETS scene)
endif()

# cleave-run's regression-trace reader (demos/run/trace.cpp needs only the core), and the program that
# derives its small seed traces from tests/regression/*.trace.
set(CLEAVE_TRACE_READER ${PROJECT_SOURCE_DIR}/demos/run/trace.cpp)
if(EXISTS ${CLEAVE_TRACE_READER})
  add_executable(fuzz_trace fuzz_trace.cpp ${CLEAVE_TRACE_READER})
  add_executable(fuzz_make_trace_seeds make_trace_seeds.cpp ${CLEAVE_TRACE_READER})
  foreach(t fuzz_trace fuzz_make_trace_seeds)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/demos/run)
    target_link_libraries(${t} PRIVATE cleave::core)
    target_compile_options(${t} PRIVATE ${CLEAVE_WARNINGS})
  endforeach()
  target_compile_options(fuzz_trace PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_trace PRIVATE -fsanitize=fuzzer)
  list(APPEND CLEAVE_FUZZ_TARGETS trace)
endif()

add_custom_target(fuzz_all DEPENDS fuzz_make_seeds)
if(TARGET fuzz_make_trace_seeds)
  add_dependencies(fuzz_all fuzz_make_trace_seeds)
endif()
foreach(t ${CLEAVE_FUZZ_TARGETS})
  add_dependencies(fuzz_all fuzz_${t})
endforeach()
