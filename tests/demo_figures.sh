#!/bin/bash
# hydrofiber demo (short, Rotne-Prager) into a folder whose name has a space and
# a quote: gnuplot is started without a shell, the script names the model, uses
# the symbols θ̃, ΔH, τ, marks S1's coinciding fibers (and not S2's), and the
# output points to the S2 discussion. Skipped (77) without gnuplot.
set -euo pipefail
cli=$1
command -v gnuplot >/dev/null || { echo "no gnuplot: skipped"; exit 77; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
out="$tmp/demo dir's"
"$cli" demo --out "$out" --t-end 30 --mobility rp >"$tmp/log"
cat "$tmp/log"
grep -q 'docs/paper/reproduction.md' "$tmp/log"
for f in thetat.png dH.png dZ.png S1/observables.png S4/observables.png; do [[ -s "$out/$f" ]] || { echo "missing $f"; exit 1; }; done
gp="$out/figures.gp"
grep -q 'Rotne–Prager–Yamakawa, ros34pw2 rtol 1e-06' "$gp"
for sym in 'θ̃ / °' 't / τ' 'ΔH / d' 'ΔZ / d'; do grep -qF "$sym" "$gp" || { echo "no '$sym' in figures.gp"; exit 1; }; done
[[ $(grep -c 'on fiber 1: mirror symmetry' "$gp") == 1 ]] || { echo "S1's coinciding fibers not marked exactly once"; exit 1; }
grep -q "t 'S3 (on S1)'" "$gp" && { echo "S3 marked as lying on S1"; exit 1; }
grep -q 'key outside' "$gp"
echo "demo figures: ok"
