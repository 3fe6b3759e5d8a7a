# cleave::bullet — the thin Bullet adapter (btActionInterface + dynamic proxy rigid bodies).
if(CLEAVE_BULLET_DOUBLE)
  set(CLEAVE_BULLET_SCALAR_BYTES 8)
  set(CLEAVE_BULLET_OTHER_PC bullet)  # the opposite precision, for the mismatch checks below
else()
  set(CLEAVE_BULLET_SCALAR_BYTES 4)
  set(CLEAVE_BULLET_OTHER_PC bullet-float64)
endif()
# Bullet's imported targets (cleaveBullet::*) are found in the top-level CMakeLists.txt.
find_package(ccd REQUIRED CONFIG)  # libccd (its own CMake package, target ccd): GJK/EPA of the particle contacts

file(GLOB CLEAVE_BULLET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(cleave_bullet ${CLEAVE_BULLET_SOURCES})
add_library(cleave::bullet ALIAS cleave_bullet)
set_target_properties(cleave_bullet PROPERTIES EXPORT_NAME bullet OUTPUT_NAME cleave_bullet POSITION_INDEPENDENT_CODE ON)
target_include_directories(cleave_bullet
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# CLEAVE_BULLET_SCALAR_BYTES lets precision.h static_assert that users compile with the same btScalar.
# No BulletSoftBody: the plugin does not use it (the bench and tests that build btSoftBody worlds link it).
target_compile_definitions(cleave_bullet PUBLIC CLEAVE_BULLET_SCALAR_BYTES=${CLEAVE_BULLET_SCALAR_BYTES})
target_link_libraries(cleave_bullet PUBLIC cleave::core cleaveBullet::Dynamics cleaveBullet::Collision cleaveBullet::LinearMath)
target_link_libraries(cleave_bullet PRIVATE ccd)
target_compile_options(cleave_bullet PRIVATE ${CLEAVE_WARNINGS})
include(GNUInstallDirs)
if(NOT CLEAVE_CORE_PREBUILT)  # such a build installs nothing (CMakeLists.txt)
  install(TARGETS cleave_bullet EXPORT cleaveTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/cleave/bullet DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/cleave FILES_MATCHING PATTERN "*.h")
endif()

# Precision mismatch checks (built only by the tests below, never by `all`):
#  - compile: a user TU built with the other btScalar must stop at precision.h's static_assert;
#  - link: the plugin linked to the other precision's Bullet must miss btRigidBody::setDamping(btScalar, btScalar).
if(CLEAVE_BUILD_TESTS)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(CLEAVE_BULLET_OTHER QUIET ${CLEAVE_BULLET_OTHER_PC})
  add_executable(cleave_bullet_mismatch_compile EXCLUDE_FROM_ALL ${CMAKE_CURRENT_SOURCE_DIR}/check/precision_user.cpp)
  target_link_libraries(cleave_bullet_mismatch_compile PRIVATE cleave::bullet)  # the source flips BT_USE_DOUBLE_PRECISION
  enable_testing()
  add_test(NAME cleave_bullet_precision_mismatch_compile
    COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target cleave_bullet_mismatch_compile)
  set_tests_properties(cleave_bullet_precision_mismatch_compile PROPERTIES
    PASS_REGULAR_EXPRESSION "btScalar of the Bullet headers differs" LABELS plugin RESOURCE_LOCK cleave_build_tree)
  if(CLEAVE_BULLET_OTHER_FOUND)
    add_executable(cleave_bullet_mismatch_link EXCLUDE_FROM_ALL ${CMAKE_CURRENT_SOURCE_DIR}/check/precision_link.cpp)
    target_include_directories(cleave_bullet_mismatch_link PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${cleaveBullet_INCLUDE_DIR}
      $<TARGET_PROPERTY:cleave_core,INTERFACE_INCLUDE_DIRECTORIES>)
    if(CLEAVE_BULLET_DOUBLE)
      target_compile_definitions(cleave_bullet_mismatch_link PRIVATE BT_USE_DOUBLE_PRECISION)
    endif()
    target_compile_definitions(cleave_bullet_mismatch_link PRIVATE CLEAVE_BULLET_SCALAR_BYTES=${CLEAVE_BULLET_SCALAR_BYTES})
    # The plugin archive first, then the wrong Bullet: the plugin's btScalar symbols stay unresolved.
    target_link_libraries(cleave_bullet_mismatch_link PRIVATE $<TARGET_FILE:cleave_bullet> cleave_core ${CLEAVE_BULLET_OTHER_LINK_LIBRARIES})
    add_dependencies(cleave_bullet_mismatch_link cleave_bullet)
    add_test(NAME cleave_bullet_precision_mismatch_link
      COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target cleave_bullet_mismatch_link)
    set_tests_properties(cleave_bullet_precision_mismatch_link PROPERTIES
      PASS_REGULAR_EXPRESSION "undefined reference to `btRigidBody::setDamping" LABELS plugin RESOURCE_LOCK cleave_build_tree)
  endif()
endif()
