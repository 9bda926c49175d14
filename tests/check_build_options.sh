#!/bin/bash
# The build options' defaults and conventions, by configuring (not building)
# the source tree in temporary folders: BUILD_SHARED_LIBS (default ON) is the
# default of HF_BUILD_SHARED; warnings are errors only when asked, by
# -DHF_WERROR=ON or HF_WERROR=ON in the environment of the first configure.
set -euo pipefail
src=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cache() { sed -n "s/^$2:BOOL=//p" "$1/CMakeCache.txt"; }
expect() { [[ "$(cache "$1" "$2")" == "$3" ]] || { echo "$1: $2 = '$(cache "$1" "$2")', expected $3"; exit 1; }; }
conf() { local d=$1; shift; cmake -G "Unix Makefiles" -S "$src" -B "$tmp/$d" -DHF_BUILD_TESTS=OFF -DHF_BUILD_EXAMPLES=OFF \
  -DHF_BUILD_FORTRAN=OFF -DHF_BUILD_CXX=OFF "$@" >"$tmp/$d.log" 2>&1 || { cat "$tmp/$d.log"; exit 1; }; }
(unset HF_WERROR; conf plain)
expect "$tmp/plain" BUILD_SHARED_LIBS ON
expect "$tmp/plain" HF_BUILD_SHARED ON
expect "$tmp/plain" HF_BUILD_STATIC ON
expect "$tmp/plain" HF_WERROR OFF
(unset HF_WERROR; conf static -DBUILD_SHARED_LIBS=OFF)
expect "$tmp/static" HF_BUILD_SHARED OFF
expect "$tmp/static" HF_BUILD_STATIC ON
HF_WERROR=ON conf ci
expect "$tmp/ci" HF_WERROR ON
(unset HF_WERROR; conf werror -DHF_WERROR=ON)
expect "$tmp/werror" HF_WERROR ON
# the library targets each configuration makes (Makefile generator: one rule per target)
has() { grep -q "^$2:" "$1/lib/Makefile"; }
has "$tmp/plain" hydrofiber && has "$tmp/plain" hydrofiber_static || { echo "default: not both libraries"; exit 1; }
if has "$tmp/static" hydrofiber; then echo "BUILD_SHARED_LIBS=OFF still builds the shared library"; exit 1; fi
has "$tmp/static" hydrofiber_static || { echo "BUILD_SHARED_LIBS=OFF: no static library"; exit 1; }
echo "build options: ok"
