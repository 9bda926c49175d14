#!/bin/bash
# The README's "Using it" section as a user follows it: the C program, the
# build-and-run command and the CMake file are extracted from README.md, built
# against an install of this build tree in a temporary prefix, and run; the
# program must print what the README says it prints.
set -euo pipefail
build=$1 src=$2 cc=${3:-cc}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
readme="$src"/README.md
# block LANG: the lines between "```LANG" and the next "```" inside "## Using it"
block() { awk -v lang="$1" '/^## /{u=($0=="## Using it")} u&&$0=="```"lang{f=1;next} f&&/^```$/{exit} f' "$readme"; }
block c >"$tmp/falling.c"
shcmd=$(block sh)
mkdir -p "$tmp/cm"
block cmake >"$tmp/cm/CMakeLists.txt"
expected=$(sed -n 's/.*(it prints `\(.*\)`).*/\1/p' "$readme")
for what in falling.c:"$(head -c 1 "$tmp/falling.c")" sh:"$shcmd" cmake:"$(head -c 1 "$tmp/cm/CMakeLists.txt")" expected:"$expected"; do
  [[ -n "${what#*:}" ]] || { echo "README.md: no ${what%%:*} in '## Using it'"; exit 1; }
done
cp "$tmp/falling.c" "$tmp/cm/"
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
libdir=$(dirname "$(find "$tmp/prefix" -name hydrofiber.pc | head -n 1)")/..
libdir=$(cd "$libdir" && pwd)
# another prefix than /usr/local, as the README says: PKG_CONFIG_PATH (the
# command's rpath finds the library: no LD_LIBRARY_PATH)
export PKG_CONFIG_PATH=$libdir/pkgconfig
unset LD_LIBRARY_PATH
check() { # OUTPUT: the expected line, numbers to 1e-3 (BLAS round-off)
  python3 - "$1" "$expected" <<'PY' || { echo "printed '$1', README says '$expected'"; exit 1; }
import re, sys
got, want = sys.argv[1].strip(), sys.argv[2].strip()
num = r"-?\d+(?:\.\d+)?"
assert re.sub(num, "#", got) == re.sub(num, "#", want), "text differs"
for a, b in zip(re.findall(num, got), re.findall(num, want)):
    assert abs(float(a) - float(b)) <= 1e-3, (a, b)
PY
}
out=$(cd "$tmp" && PATH="$(dirname "$(command -v "$cc")"):$PATH" bash -c "${shcmd//cc /$cc }")
check "$out"
echo "README command: $out"
cmake -S "$tmp/cm" -B "$tmp/cm/b" -DCMAKE_PREFIX_PATH="$tmp/prefix" -DCMAKE_C_COMPILER="$cc" >/dev/null
cmake --build "$tmp/cm/b" >/dev/null
out=$("$tmp/cm/b/falling")
check "$out"
echo "README CMake file: $out"
