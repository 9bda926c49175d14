#!/bin/sh
# Prints the names of the functions declared HF_API in the given headers, one a
# line, in header order (an independent reading of the headers, used to check
# the Fortran module, the API test table and the C++ linkage of each header).
exec awk '
  /^[ \t]*\/\*/ { c = ($0 !~ /\*\//); next }
  c { if ($0 ~ /\*\//) c = 0; next }
  /^HF_API/ { d = "" ; on = 1 }
  on { d = d " " $0; if (d ~ /\(/) { sub(/\(.*/, "", d); n = split(d, W, /[ \t*]+/); print W[n]; on = 0 } }
' "$@"
