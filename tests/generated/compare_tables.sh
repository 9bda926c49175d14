#!/bin/sh
# Compare a regenerated table with the committed one, number by number.
# The generator's last bits depend on the machine's libm (FMA or not), so the
# numbers must agree to 1e-15 absolute + 1e-12 relative, and everything that is
# not a number must agree exactly.
set -eu
[ $# -eq 2 ] || { echo "usage: $0 regenerated.c committed.c" >&2; exit 2; }
awk -v other="$2" '
function isnum(s) { return s ~ /^[-+]?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?,?$/ }
BEGIN { bad = 0; n = 0 }
{
  if ((getline line < other) <= 0) { print "committed table is shorter (line " NR ")"; exit 1 }
  na = split($0, a, /[ \t]+/); nb = split(line, b, /[ \t]+/)
  if (na != nb) { print "line " NR ": token count differs"; bad++; next }
  for (i = 1; i <= na; i++) {
    if (a[i] == b[i]) continue
    if (isnum(a[i]) && isnum(b[i])) {
      x = a[i] + 0; y = b[i] + 0; d = x - y; if (d < 0) d = -d
      m = (x < 0 ? -x : x); if (m < 1) m = 1
      if (d <= 1e-15 + 1e-12 * m) { n++; continue }
    }
    print "line " NR ": " a[i] " != " b[i]; bad++
  }
}
END {
  if ((getline line < other) > 0) { print "committed table is longer"; exit 1 }
  if (bad) { print bad " differences"; exit 1 }
  print "tables agree (" n " numbers differ in the last bits only)"
}' "$1"
