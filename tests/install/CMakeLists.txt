# install_find_package: `cmake --install` this build into a fresh prefix, then configure, build and run
# a tiny outside project (outside/) that finds it with find_package(cleave) and links cleave::core and,
# when the plugin is built, cleave::bullet. Catches exports that point into the source or build tree,
# missing installed headers and missing dependencies in cleaveConfig.cmake.
set(CLEAVE_OUTSIDE_BULLET OFF)
if(TARGET cleave_bullet)
  set(CLEAVE_OUTSIDE_BULLET ON)
endif()
set(CLEAVE_OUTSIDE_FLAGS "")
if(CLEAVE_SANITIZE)
  set(CLEAVE_OUTSIDE_FLAGS "-fsanitize=address,undefined")  # the installed libraries need the runtime
endif()
add_test(NAME install_find_package
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_install.sh ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR}
    ${CMAKE_CURRENT_SOURCE_DIR}/outside ${CMAKE_CURRENT_BINARY_DIR}/outside ${CLEAVE_OUTSIDE_BULLET}
    ${CMAKE_CXX_COMPILER} "${CMAKE_GENERATOR}" "${CLEAVE_OUTSIDE_FLAGS}" ${PROJECT_SOURCE_DIR})
set_tests_properties(install_find_package PROPERTIES LABELS install TIMEOUT 300
  PASS_REGULAR_EXPRESSION "install_find_package: ok")
