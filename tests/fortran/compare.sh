#!/bin/bash
# Runs the Fortran example and its C twin with the same arguments and compares
# every number: |f - c| <= TOL * max(1, |c|). Usage: compare.sh FORTRAN_EXE C_EXE TOL [ARGS...]
set -euo pipefail
fexe=$1 cexe=$2 tol=$3
shift 3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$fexe" "$@" > "$tmp/f.txt"
"$cexe" "$@" > "$tmp/c.txt"
nf=$(wc -l < "$tmp/f.txt") nc=$(wc -l < "$tmp/c.txt")
[[ "$nf" -eq "$nc" && "$nf" -gt 0 ]] || { echo "line counts differ or are zero: Fortran $nf, C $nc"; exit 1; }
paste -d '|' "$tmp/f.txt" "$tmp/c.txt" | awk -F '|' -v tol="$tol" '
  { nf = split($1, F, " "); nc = split($2, C, " ")
    if (nf != nc || nf != 17) { printf "line %d: %d Fortran fields, %d C fields\n", NR, nf, nc; bad = 1; next }
    for (i = 1; i <= nf; i++) {
      f = F[i] + 0; c = C[i] + 0; d = f - c; if (d < 0) d = -d
      s = c < 0 ? -c : c; if (s < 1) s = 1
      if (d / s > maxd) maxd = d / s
      if (d > tol * s) { printf "line %d field %d: Fortran %s, C %s\n", NR, i, F[i], C[i]; bad = 1 }
    } }
  END { printf "Fortran vs C: %d lines x 17 numbers, largest relative difference %.3g (tolerance %s)\n", NR, maxd, tol
        exit bad }'
