# cleave::core — Eigen only, no Bullet.
# GNUInstallDirs first: CMAKE_INSTALL_INCLUDEDIR must be set before the INSTALL_INTERFACE below uses it (on a
# fresh configure it is not yet in the cache, and the installed cleave::core would have no include path).
include(GNUInstallDirs)
file(GLOB_RECURSE CLEAVE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(cleave_core ${CLEAVE_CORE_SOURCES})
add_library(cleave::core ALIAS cleave_core)
set_target_properties(cleave_core PROPERTIES EXPORT_NAME core OUTPUT_NAME cleave_core POSITION_INDEPENDENT_CODE ON)
target_include_directories(cleave_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(cleave_core PUBLIC Eigen3::Eigen Threads::Threads)
target_compile_options(cleave_core PRIVATE ${CLEAVE_WARNINGS})
install(TARGETS cleave_core EXPORT cleaveTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/cleave DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h"
  PATTERN "bullet" EXCLUDE)
