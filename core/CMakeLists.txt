# cleave::core — Eigen only, no Bullet.
# GNUInstallDirs first: CMAKE_INSTALL_INCLUDEDIR must be set before the INSTALL_INTERFACE below uses it (on a
# fresh configure it is not yet in the cache, and the installed cleave::core would have no include path).
include(GNUInstallDirs)
if(CLEAVE_CORE_PREBUILT)
  # The core of another build of this tree (the core does not depend on Bullet's precision), so a second
  # plugin build needs no second core build. Nothing is installed from such a build.
  add_library(cleave_core STATIC IMPORTED GLOBAL)
  set_target_properties(cleave_core PROPERTIES IMPORTED_LOCATION ${CLEAVE_CORE_PREBUILT}
    INTERFACE_INCLUDE_DIRECTORIES ${CMAKE_CURRENT_SOURCE_DIR}/include
    INTERFACE_LINK_LIBRARIES "Eigen3::Eigen;Threads::Threads" INTERFACE_COMPILE_FEATURES cxx_std_20)
  add_library(cleave::core ALIAS cleave_core)
  return()
endif()
file(GLOB_RECURSE CLEAVE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(cleave_core ${CLEAVE_CORE_SOURCES})
add_library(cleave::core ALIAS cleave_core)
set_target_properties(cleave_core PROPERTIES EXPORT_NAME core OUTPUT_NAME cleave_core POSITION_INDEPENDENT_CODE ON)
target_include_directories(cleave_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cleave_core PUBLIC Eigen3::Eigen Threads::Threads)
target_compile_features(cleave_core PUBLIC cxx_std_20)  # the public headers use std::span and designated initialisers
target_compile_options(cleave_core PRIVATE ${CLEAVE_WARNINGS})
install(TARGETS cleave_core EXPORT cleaveTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/cleave DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h"
  PATTERN "bullet" EXCLUDE)
