#!/bin/bash
# Installs the build tree into a temporary prefix, then builds and runs, as an
# outside project would:
#  - the C++ example with find_package (examples/cpp/consumer) and with pkg-config;
#  - the Fortran example with find_package (examples/fortran/consumer), with
#    pkg-config hydrofiber-fortran, and against a module compiled from the
#    installed source (hydrofiber.f90), as a user of another compiler would.
# Usage: install_bindings.sh BUILD SRC CC CXX FC   (CXX, FC may be "": skipped)
set -euo pipefail
build=$1 src=$2 cc=$3 cxx=$4 fc=$5
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
pc=$(dirname "$(find "$tmp/prefix" -name hydrofiber.pc | head -n 1)")
libdir=$(cd "$pc/.." && pwd)
export PKG_CONFIG_PATH="$pc" OPENBLAS_NUM_THREADS=1
shared=0
ls "$libdir"/libhydrofiber.so >/dev/null 2>&1 && shared=1
pclibs() { if (( shared )); then pkg-config --libs "$@"; echo " -Wl,-rpath,$libdir"; else pkg-config --static --libs "$@"; fi; }
n=0
if [[ -n "$cxx" ]]; then
  cmake -S "$src/examples/cpp/consumer" -B "$tmp/cpp" -DCMAKE_PREFIX_PATH="$tmp/prefix" \
    -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" >/dev/null
  cmake --build "$tmp/cpp" >/dev/null
  "$tmp/cpp/settling_pair" >/dev/null
  # shellcheck disable=SC2046
  "$cxx" -std=c++17 -pedantic -Wall -Wextra -Werror "$src/examples/cpp/settling_pair.cpp" \
    $(pkg-config --cflags hydrofiber) $(pclibs hydrofiber) -o "$tmp/cpp_pc"
  "$tmp/cpp_pc" >/dev/null
  echo "C++: find_package and pkg-config consumers run"
  n=$((n + 2))
fi
if [[ -n "$fc" ]]; then
  [[ -f "$tmp/prefix/include/hydrofiber/fortran/hydrofiber.mod" ]] || { echo "hydrofiber.mod not installed"; exit 1; }
  [[ -f "$tmp/prefix/include/hydrofiber/fortran/hydrofiber.f90" ]] || { echo "hydrofiber.f90 not installed"; exit 1; }
  cmake -S "$src/examples/fortran/consumer" -B "$tmp/f" -DCMAKE_PREFIX_PATH="$tmp/prefix" \
    -DCMAKE_C_COMPILER="$cc" -DCMAKE_Fortran_COMPILER="$fc" >/dev/null
  cmake --build "$tmp/f" >/dev/null
  "$tmp/f/s1" 3 1 > "$tmp/f.txt"
  # shellcheck disable=SC2046
  "$fc" -std=f2008 -Wall -Werror "$src/examples/fortran/s1.f90" $(pkg-config --cflags hydrofiber-fortran) \
    $(pclibs hydrofiber-fortran) -o "$tmp/f_pc"
  "$tmp/f_pc" 3 1 > "$tmp/f_pc.txt"
  # the module compiled from the installed source, linked to the C library only
  mkdir "$tmp/own"
  (cd "$tmp/own" && "$fc" -std=f2008 -c -I"$tmp/prefix/include/hydrofiber/fortran" \
     "$tmp/prefix/include/hydrofiber/fortran/hydrofiber.f90" -o hydrofiber.o)
  # shellcheck disable=SC2046
  "$fc" -std=f2008 -I"$tmp/own" "$src/examples/fortran/s1.f90" "$tmp/own/hydrofiber.o" \
    $(pclibs hydrofiber) -o "$tmp/f_own"
  "$tmp/f_own" 3 1 > "$tmp/f_own.txt"
  cmp "$tmp/f.txt" "$tmp/f_pc.txt" && cmp "$tmp/f.txt" "$tmp/f_own.txt"
  [[ $(wc -l < "$tmp/f.txt") -eq 4 ]] || { echo "unexpected Fortran output"; cat "$tmp/f.txt"; exit 1; }
  echo "Fortran: find_package, pkg-config and rebuilt-module consumers run and agree"
  n=$((n + 3))
fi
echo "install bindings: $n consumers ok"
