cmake_minimum_required(VERSION 3.20)
project(cleave VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CLEAVE_BULLET_DOUBLE "Build the Bullet plugin against Debian's double-precision Bullet (bullet-float64)" OFF)
option(CLEAVE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CLEAVE_TSAN "Build with ThreadSanitizer (scripts/test-tsan)" OFF)
option(CLEAVE_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(CLEAVE_WERROR "Treat compiler warnings as errors" OFF)
option(CLEAVE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CLEAVE_BUILD_PLUGIN "Build the Bullet plugin (cleave::bullet)" ON)
option(CLEAVE_BUILD_DEMOS "Build cleave-run and the demos" ON)
option(CLEAVE_BUILD_BENCH "Build the benchmark programs" ON)
set(CLEAVE_CORE_PREBUILT "" CACHE FILEPATH
  "Link this libcleave_core.a (built from this tree with the same compiler) instead of building the core")

set(CLEAVE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(CLEAVE_WERROR)
  list(APPEND CLEAVE_WARNINGS -Werror)
endif()

if(CLEAVE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(CLEAVE_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

list(PREPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)  # FindcleaveBullet.cmake
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

add_subdirectory(core)
if(CLEAVE_BUILD_PLUGIN AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plugin/CMakeLists.txt)
  # Bullet as imported targets (cmake/FindcleaveBullet.cmake), here so that the plugin, its tests and the
  # bench all see them; the installed package finds them again on the user's machine.
  set(cleaveBullet_DOUBLE ${CLEAVE_BULLET_DOUBLE})
  find_package(cleaveBullet REQUIRED)
  add_subdirectory(plugin)
endif()
if(CLEAVE_BUILD_DEMOS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/demos/CMakeLists.txt)
  add_subdirectory(demos)
endif()
if(CLEAVE_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(CLEAVE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Package config so an outside project can find_package(cleave).
if(CLEAVE_CORE_PREBUILT)
  return()  # the core is not ours to install
endif()
include(CMakePackageConfigHelpers)
include(GNUInstallDirs)
set(CLEAVE_PACKAGE_HAS_BULLET OFF)
if(TARGET cleave_bullet)
  set(CLEAVE_PACKAGE_HAS_BULLET ON)
endif()
install(EXPORT cleaveTargets NAMESPACE cleave:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cleave)
configure_package_config_file(cmake/cleaveConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/cleaveConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cleave)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cleaveConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cleaveConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/cleaveConfigVersion.cmake
  ${CMAKE_CURRENT_SOURCE_DIR}/cmake/FindcleaveBullet.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/cleave)
