# Finds Bullet for cleave::bullet, in the build and for users of the installed package, as imported
# targets (so exported targets name no library path of the machine that built them):
#   cleaveBullet::LinearMath, cleaveBullet::Collision, cleaveBullet::Dynamics  (what cleave::bullet links)
#   cleaveBullet::SoftBody                                                    (only where btSoftBody is used)
# cleaveBullet_DOUBLE ON selects Debian's double-precision libraries (the "-float64" names) and
# defines BT_USE_DOUBLE_PRECISION for their users. Bullet elsewhere: add its prefix to CMAKE_PREFIX_PATH.
include(FindPackageHandleStandardArgs)
set(_cleave_bt_suffix "")
if(cleaveBullet_DOUBLE)
  set(_cleave_bt_suffix "-float64")
endif()
find_path(cleaveBullet_INCLUDE_DIR btBulletDynamicsCommon.h PATH_SUFFIXES bullet)
set(_cleave_bt_vars cleaveBullet_INCLUDE_DIR)
foreach(_part LinearMath Collision Dynamics SoftBody)
  set(_lib ${_part})
  if(NOT _part STREQUAL "LinearMath")
    set(_lib Bullet${_part})
  endif()
  find_library(cleaveBullet_${_part}${_cleave_bt_suffix}_LIBRARY NAMES ${_lib}${_cleave_bt_suffix})
  list(APPEND _cleave_bt_vars cleaveBullet_${_part}${_cleave_bt_suffix}_LIBRARY)
endforeach()
find_package_handle_standard_args(cleaveBullet REQUIRED_VARS ${_cleave_bt_vars})

if(cleaveBullet_FOUND AND NOT TARGET cleaveBullet::LinearMath)
  set(_cleave_bt_deps_SoftBody Dynamics)
  set(_cleave_bt_deps_Dynamics Collision)
  set(_cleave_bt_deps_Collision LinearMath)
  foreach(_part LinearMath Collision Dynamics SoftBody)
    add_library(cleaveBullet::${_part} UNKNOWN IMPORTED)
    set_target_properties(cleaveBullet::${_part} PROPERTIES
      IMPORTED_LOCATION "${cleaveBullet_${_part}${_cleave_bt_suffix}_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${cleaveBullet_INCLUDE_DIR}")
    if(DEFINED _cleave_bt_deps_${_part})
      set_target_properties(cleaveBullet::${_part} PROPERTIES
        INTERFACE_LINK_LIBRARIES cleaveBullet::${_cleave_bt_deps_${_part}})
    endif()
    if(cleaveBullet_DOUBLE)
      set_target_properties(cleaveBullet::${_part} PROPERTIES INTERFACE_COMPILE_DEFINITIONS BT_USE_DOUBLE_PRECISION)
    endif()
  endforeach()
endif()
unset(_cleave_bt_suffix)
unset(_cleave_bt_vars)
