#!/bin/bash
# Checks the printed numbers of `hydrofiber-sweep ... --list` (its output in
# file $1, fall depth $2 d, mobility rp):
# - runs of two 2-bead fibers at deviation scale 0 (parallel, horizontal,
#   4.7 d apart along y) against the exact Rotne-Prager fall: the four beads
#   are equivalent and the tensors' horizontal parts vanish, so the pair falls
#   rigidly at v = F/(6 pi eta a) + sum_j F/(8 pi eta r_j) (1 + 2a^2/(3 r_j^2))
#   (r_j: 1.01, 4.7 and their hypotenuse), stopping at the first output time
#   (every 5 tau) at or below the depth;
# - the table's counts against a recount of the listed runs.
set -euo pipefail
out=$1 depth=$2
awk -F'|' -v depth="$depth" '
function abs(x) { return x < 0 ? -x : x }
BEGIN {
  pi = 3.14159265358979323846; a = 0.5; eta = 1 / pi; F = 0.25
  r[1] = 1.01; r[2] = 4.7; r[3] = sqrt(1.01 * 1.01 + 4.7 * 4.7)
  v = F / (6 * pi * eta * a)
  for (k = 1; k <= 3; k++) v += F / (8 * pi * eta * r[k]) * (1 + 2 * a * a / (3 * r[k] * r[k]))
  t_stop = 5 * int(depth / (5 * v) + 1)       # first multiple of 5 past depth / v
  bad = 0; nexact = 0; nlist = 0
}
/^\| run \|/ { list = 1; next }
list && NF >= 10 && $2 ~ /[0-9]/ {
  n = $3 + 0; s = $4 + 0; dH0 = $5 + 0; dH1 = $6 + 0; dZ1 = $7 + 0; t = $8 + 0; zc = $9 + 0
  ok = $10 ~ /ok/
  key = n " " s
  if (!ok) got[key, 4]++
  else got[key, (dH1 > 1.5 * dH0 && abs(dZ1) > 2) ? 2 : (dH1 > 1.5 * dH0) ? 1 : (abs(dZ1) > 2) ? 3 : 0]++
  nlist++
  if (n == 2 && s == 0) {
    nexact++
    e = abs(zc + v * t) / (v * t); if (e > emax) emax = e
    if (!ok || abs(dH0 - 4.7) > 1e-15 || abs(dH1 - 4.7) > 1e-13 || abs(dZ1) > 1e-13 || t != t_stop || e > 5e-15) {
      printf "run %s: dH0 %.17g dH1 %.17g dZ1 %.3g t %g (exact %g) zc %.17g (exact %.17g, rel. error %.2e)\n", $2, dH0, dH1, dZ1, t, t_stop, zc, -v * t, e
      bad = 1
    }
  }
  next
}
!list && /^\| [0-9]+ \| / {
  rows++
  for (c = 0; c < 5; c++) want[$2 + 0 " " $3 + 0, c] = $(4 + c) + 0
  cells[$2 + 0 " " $3 + 0] = 1
}
END {
  for (key in cells)
    for (c = 0; c < 5; c++)
      if (want[key, c] != got[key, c] + 0) { printf "table cell (%s, %d) = %d, the listed runs give %d\n", key, c, want[key, c], got[key, c]; bad = 1 }
  if (nexact == 0 || rows == 0 || nlist == 0) { print "no runs of two 2-bead fibers at scale 0, or no table"; bad = 1 }
  if (bad) exit 1
  printf "sweep: %d runs listed, %d against the exact fall speed %.17g d/tau (largest rel. error %.1e): ok\n", nlist, nexact, v, emax
}' "$out"
