#!/bin/bash
# Install the build tree into a temporary prefix, then build and run the
# out-of-tree consumer with find_package and with plain pkg-config, against the
# shared and the static library.
set -euo pipefail
build=$1 src=$2 cc=${3:-cc}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
libdir=$(dirname "$(find "$tmp/prefix" -name hydrofiber.pc | head -n 1)")/..
# CMake package
cmake -S "$src/examples/consumer" -B "$tmp/cm" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_C_COMPILER="$cc" >/dev/null
cmake --build "$tmp/cm" >/dev/null
"$tmp/cm/consumer"
[[ ! -x "$tmp/cm/consumer_static" ]] || "$tmp/cm/consumer_static"
# pkg-config
export PKG_CONFIG_PATH="$libdir/pkgconfig"
cflags=$(pkg-config --cflags hydrofiber)
[[ "$cflags" == "-I"*"/include " || "$cflags" == "-I"*"/include" ]] || { echo "unexpected cflags: $cflags"; exit 1; }
if ls "$libdir"/libhydrofiber.so >/dev/null 2>&1; then
  "$cc" -std=c11 "$src/examples/consumer/main.c" $cflags $(pkg-config --libs hydrofiber) -Wl,-rpath,"$libdir" -o "$tmp/pc_shared"
  "$tmp/pc_shared"
fi
if ls "$libdir"/libhydrofiber.a >/dev/null 2>&1; then
  libs=$(pkg-config --static --libs hydrofiber | sed 's/-lhydrofiber/-Wl,-Bstatic -lhydrofiber -Wl,-Bdynamic/')
  "$cc" -std=c11 "$src/examples/consumer/main.c" $cflags $libs -o "$tmp/pc_static"
  if ldd "$tmp/pc_static" | grep -q libhydrofiber; then echo "static consumer links the shared library"; exit 1; fi
  "$tmp/pc_static"
fi
echo "install consumer: ok"
