# A project outside the cleave tree: it sees cleave only through the installed package. It sets no C++
# standard of its own: cleave's targets carry cxx_std_20 as a usage requirement.
cmake_minimum_required(VERSION 3.20)
project(cleave_outside LANGUAGES CXX)
option(CLEAVE_OUTSIDE_BULLET "Also build against cleave::bullet (must then be exported)" OFF)

find_package(cleave 0.1 REQUIRED)
message(STATUS "cleave found in ${cleave_DIR}")

add_executable(outside_core core_user.cpp)
target_link_libraries(outside_core PRIVATE cleave::core)

if(CLEAVE_OUTSIDE_BULLET)
  if(NOT TARGET cleave::bullet)
    message(FATAL_ERROR "the installed cleave package does not export cleave::bullet")
  endif()
  add_executable(outside_bullet bullet_user.cpp)
  target_link_libraries(outside_bullet PRIVATE cleave::bullet)
endif()
