# One GoogleTest executable per test file, so each concept's tests build and run alone.
find_package(GTest REQUIRED)
include(GoogleTest)
set(CLEAVE_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(CLEAVE_ASSETS ${PROJECT_SOURCE_DIR}/demos/assets)

# What the core tests share: the from-scratch topology reference (an oracle, not part of the library).
add_library(cleave_core_test_support STATIC ${CMAKE_CURRENT_SOURCE_DIR}/support/topology_reference.cpp)
target_link_libraries(cleave_core_test_support PUBLIC cleave::core)
target_include_directories(cleave_core_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support ${PROJECT_SOURCE_DIR}/core/src)
target_compile_options(cleave_core_test_support PRIVATE ${CLEAVE_WARNINGS})

# The entry point every test executable shares, compiled once.
add_library(cleave_test_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/support/test_main.cpp)
target_link_libraries(cleave_test_main PUBLIC GTest::gtest)
target_compile_options(cleave_test_main PRIVATE ${CLEAVE_WARNINGS})

# tests/core/<subsystem>/ mirrors core/src/<subsystem>/.
file(GLOB_RECURSE CLEAVE_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/core/test_*.cpp)
foreach(src ${CLEAVE_CORE_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE cleave_core_test_support cleave_test_main GTest::gtest)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/demos)
  target_compile_definitions(${name} PRIVATE CLEAVE_TEST_DATA="${CLEAVE_TEST_DATA}" CLEAVE_ASSETS="${CLEAVE_ASSETS}")
  target_compile_options(${name} PRIVATE ${CLEAVE_WARNINGS})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)
endforeach()

if(TARGET cleave_bullet)
  file(GLOB CLEAVE_PLUGIN_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/plugin/test_*.cpp)
  foreach(src ${CLEAVE_PLUGIN_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE cleave::bullet cleaveBullet::SoftBody cleave_test_main GTest::gtest)  # btSoftRigidDynamicsWorld
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support ${PROJECT_SOURCE_DIR}/core/src)
    target_compile_definitions(${name} PRIVATE CLEAVE_TEST_DATA="${CLEAVE_TEST_DATA}" CLEAVE_ASSETS="${CLEAVE_ASSETS}")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS plugin)
  endforeach()
  add_test(NAME readme_bullet_example_matches COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_example.sh
    "## Using the Bullet plugin" tests/plugin/test_readme_bullet_example.cpp)
  set_tests_properties(readme_bullet_example_matches PROPERTIES LABELS plugin)
endif()

# cleave-run's trace format (demos/run/trace.cpp needs only the core): read from memory, refusals, the
# trace fuzzer's seeds and crash files.
add_executable(test_trace demos/test_trace.cpp ${PROJECT_SOURCE_DIR}/demos/run/trace.cpp)
target_link_libraries(test_trace PRIVATE cleave::core cleave_test_main GTest::gtest)
target_include_directories(test_trace PRIVATE ${PROJECT_SOURCE_DIR}/demos/run)
target_compile_definitions(test_trace PRIVATE CLEAVE_TEST_DATA="${CLEAVE_TEST_DATA}"
  CLEAVE_REGRESSION_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regression")
target_compile_options(test_trace PRIVATE ${CLEAVE_WARNINGS})
gtest_discover_tests(test_trace DISCOVERY_TIMEOUT 60 PROPERTIES LABELS demos)

add_test(NAME readme_example_matches COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_readme_example.sh)

# The host job-system example (demos/job_system): states equal to one thread's, on 2 and 4 host threads.
if(TARGET cleave-job-system)
  add_test(NAME job_system_example_2_threads COMMAND cleave-job-system --threads 2 --steps 40)
  add_test(NAME job_system_example_4_threads COMMAND cleave-job-system --threads 4 --steps 40)
  set_tests_properties(job_system_example_2_threads job_system_example_4_threads PROPERTIES LABELS demos)
endif()

if(CLEAVE_FUZZ)
  add_subdirectory(fuzz)
endif()
add_subdirectory(soak)
if(NOT CLEAVE_CORE_PREBUILT)
  add_subdirectory(install)  # cmake --install + find_package(cleave) from an outside project
endif()
add_subdirectory(docs)
if(CLEAVE_BUILD_BENCH)
  add_subdirectory(bench)  # the bench programs' command lines (--help, refused options)
endif()

if(TARGET cleave-run)
  add_subdirectory(regression)  # cleave-run: golden traces, scene runs and their outputs, bad scenes
  # The paper's sphere drop (demos/scenes/sphere_drop.json) breaks hard and not soft, run as cleave-run runs it.
  add_executable(test_scene_sphere_drop demos/test_scene_sphere_drop.cpp)
  target_link_libraries(test_scene_sphere_drop PRIVATE cleave_scene cleave_test_main GTest::gtest)
  target_compile_definitions(test_scene_sphere_drop PRIVATE CLEAVE_SCENES="${PROJECT_SOURCE_DIR}/demos/scenes")
  target_compile_options(test_scene_sphere_drop PRIVATE ${CLEAVE_WARNINGS})
  gtest_discover_tests(test_scene_sphere_drop DISCOVERY_TIMEOUT 60 PROPERTIES LABELS demos)
endif()
if(TARGET cleave-view)
  add_subdirectory(demos/viewer)  # cleave-view: its input scripts and camera, and runs under Xvfb
endif()
