#!/bin/bash
# The Fortran module binds exactly the public C API: the bind(C, name='hf_...')
# names of the module (hydrofiber.f90 and its generated include files) equal
# the HF_API functions of the headers and, when a shared library is given, the
# hf_ functions it exports.
# Usage: check_names.sh INCLUDE_DIR "MODULE_FILES..." [LIBHYDROFIBER.so]
set -euo pipefail
inc=$1 mod=$2 so=${3:-}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
sh "$here/../headers/hf_api_names.sh" "$inc"/hydrofiber/*.h | sort -u > "$tmp/headers"
# shellcheck disable=SC2086
cat $mod | tr -d ' ' | grep -io "bind(c,name=['\"]hf_[a-z0-9_]*['\"]" | sed "s/.*name=['\"]//; s/['\"]\$//" | sort -u > "$tmp/fortran"
status=0
report() { # name1 file1 name2 file2
  local extra missing
  missing=$(comm -23 "$2" "$4") extra=$(comm -13 "$2" "$4")
  if [[ -n "$missing" ]]; then echo "in $1 but not in $3:"; sed 's/^/  /' <<<"$missing"; status=1; fi
  if [[ -n "$extra" ]]; then echo "in $3 but not in $1:"; sed 's/^/  /' <<<"$extra"; status=1; fi
}
report "the headers" "$tmp/headers" "the Fortran module" "$tmp/fortran"
if [[ -n "$so" ]]; then
  nm -D --defined-only "$so" | awk '$2 == "T" && $3 ~ /^hf_/ {print $3}' | sort -u > "$tmp/exported"
  report "the shared library's exports" "$tmp/exported" "the Fortran module" "$tmp/fortran"
fi
(( status == 0 )) || exit 1
echo "fortran names: $(wc -l < "$tmp/fortran") bind(C) names = the headers' HF_API functions${so:+ = the exports of $(basename "$so")}"
