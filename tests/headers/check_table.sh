#!/bin/bash
# Every public function (HF_API in the headers) is called in the API test table.
# Usage: check_table.sh INCLUDE_DIR tests/test_api_table.c
set -euo pipefail
inc=$1 table=$2
here=$(cd "$(dirname "$0")" && pwd)
missing=""
n=0
for f in $(sh "$here/hf_api_names.sh" "$inc"/hydrofiber/*.h); do
  n=$((n + 1))
  grep -q "\\b$f(" "$table" || missing="$missing $f"
done
if [[ -n "$missing" ]]; then
  echo "public functions missing from $(basename "$table"):"
  for f in $missing; do echo "  $f"; done
  exit 1
fi
echo "api table: all $n public functions are called"
