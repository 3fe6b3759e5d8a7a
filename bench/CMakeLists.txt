# Benchmark programs (targets and how they are measured: docs/performance.md). Built with everything
# else so they always compile (-Werror in CI), never registered with ctest: benchmarks are programs,
# run by scripts/bench.
if(NOT TARGET cleave_bullet)
  message(STATUS "cleave bench: skipped (needs the Bullet plugin)")
  return()
endif()

add_library(cleave_bench_common STATIC harness.cpp scenes.cpp bullet_peers.cpp step_log.cpp streaming_pass.cpp)
target_include_directories(cleave_bench_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/demos)
target_link_libraries(cleave_bench_common PUBLIC cleave::core cleave::bullet cleaveBullet::SoftBody)  # btSoftBody peers
target_compile_options(cleave_bench_common PRIVATE ${CLEAVE_WARNINGS})
string(TOUPPER "${CMAKE_BUILD_TYPE}" CLEAVE_BENCH_BUILD_TYPE)
target_compile_definitions(cleave_bench_common PRIVATE
  CLEAVE_BENCH_COMPILER="${CMAKE_CXX_COMPILER_ID}"
  CLEAVE_BENCH_FLAGS="${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${CLEAVE_BENCH_BUILD_TYPE}}"
  CLEAVE_BENCH_ASSETS="${PROJECT_SOURCE_DIR}/demos/assets")

foreach(prog paper sweep scaling stiffness threads contacts cracks goals)
  add_executable(cleave-bench-${prog} bench_${prog}.cpp)
  target_link_libraries(cleave-bench-${prog} PRIVATE cleave_bench_common Threads::Threads)
  target_compile_options(cleave-bench-${prog} PRIVATE ${CLEAVE_WARNINGS})
endforeach()

# Bullet's deformable-solver headers (btModifiedGramSchmidt, inlined into this file) trip GCC 12's
# -Wmaybe-uninitialized inside btAlignedObjectArray; the warning is Bullet's, not ours.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(bullet_peers.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()

# cleave-bench-fracture runs the breaking scenes from their scene files (the scene code of cleave-run).
if(TARGET cleave_scene)
  add_executable(cleave-bench-fracture bench_fracture.cpp)
  target_link_libraries(cleave-bench-fracture PRIVATE cleave_bench_common cleave_scene)
  target_compile_options(cleave-bench-fracture PRIVATE ${CLEAVE_WARNINGS})
  target_compile_definitions(cleave-bench-fracture PRIVATE CLEAVE_BENCH_SOURCE="${CMAKE_CURRENT_SOURCE_DIR}")
endif()
