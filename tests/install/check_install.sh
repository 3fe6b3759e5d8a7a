#!/usr/bin/env bash
# Installs a cleave build into a fresh prefix, moves the prefix elsewhere (a package must be relocatable)
# and builds and runs the outside project against the moved copy.
#   usage: check_install.sh CMAKE BUILD_DIR OUTSIDE_SRC WORK_DIR BULLET(ON|OFF) CXX GENERATOR FLAGS SOURCE_DIR
set -euo pipefail
cmake=$1 build=$2 outside=$3 work=$4 bullet=$5 cxx=$6 generator=$7 flags=$8 source=$9
rm -rf "$work"
mkdir -p "$work"
"$cmake" --install "$build" --prefix "$work/installed" > "$work/install.log"
prefix=$work/moved/prefix
mkdir -p "$work/moved"
mv "$work/installed" "$prefix"
config=$(find "$prefix" -name cleaveConfig.cmake)
[ -n "$config" ] || { echo "FAIL: no cleaveConfig.cmake under $prefix"; exit 1; }
# The installed exports must not point back into the source or build tree (they would work here and
# nowhere else).
if grep -rlF -e "$source/" -e "$build/" "$(dirname "$config")"; then
  echo "FAIL: the installed package refers to the source or build tree (files above)"
  exit 1
fi
# Nor to the install prefix, nor to libraries by absolute path (Bullet is found again on the user's machine
# by find_dependency), and C++20 comes with the targets.
targets=$(dirname "$config")/cleaveTargets.cmake
if grep -nE -e "$work/installed" -e '"/usr/|;/usr/' "$(dirname "$config")"/cleaveTargets*.cmake; then
  echo "FAIL: the exported targets name absolute paths (lines above)"
  exit 1
fi
grep -q 'INTERFACE_COMPILE_FEATURES "cxx_std_20"' "$targets" || { echo "FAIL: cleave::core does not require cxx_std_20"; exit 1; }
if [ "$bullet" = ON ]; then
  grep -q 'find_dependency(cleaveBullet)' "$config" || { echo "FAIL: cleaveConfig.cmake does not find Bullet"; exit 1; }
  if grep -n 'SoftBody' "$targets"; then echo "FAIL: cleave::bullet links BulletSoftBody, which it does not use"; exit 1; fi
fi
"$cmake" -S "$outside" -B "$work/build" -G "$generator" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF -DCLEAVE_OUTSIDE_BULLET="$bullet" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags"
"$cmake" --build "$work/build"
"$work/build/outside_core"
[ "$bullet" = ON ] && "$work/build/outside_bullet"
echo "install_find_package: ok"
