#!/bin/sh
# A stop event inside a step (issue 10 section 1): an 8-bead fiber falls past a
# 2-bead fiber placed 1.05 d to its side; the closest end beads dip to about
# 1.4594 d near t = 112.7 tau for ~3 tau, within one step at loose tolerances.
# For each threshold D the run with --stop-dend D (and --dt-out 10, so no
# output falls in the dip) must stop with stop_reason = stop_dend within
# 0.05 tau of the first row below D of a --dt-out 0.002 run of the same scene
# and options (whose steps are the same: steps run free of the output times).
#
# usage: grazing_stop.sh HYDROFIBER STEPPER RTOL ATOL T_END D... [+OFFSET...]
#   D: an absolute threshold; +OFFSET: the fine run's minimum plus OFFSET.
set -u
hf=$1 stepper=$2 rtol=$3 atol=$4 tend=$5
shift 5
dir=grazing-$stepper-$rtol
rm -rf "$dir" && mkdir -p "$dir" || exit 1
cat > "$dir/graze.scene" <<EOF
radius      = 0.5
viscosity   = 0.3183098861837907
bead_weight = 0.25
k           = 14.544
A           = 0.91809
l0          = 1.01
stretching  = fene
mobility    = multipole
order       = 3
lubrication = on
stepper     = $stepper
rtol        = $rtol
atol        = $atol
t_end       = $tend
fiber 8 0 0 0 0 0
fiber 2 1.05 0 -12 0 0
EOF
"$hf" run "$dir/graze.scene" --out "$dir/fine" --dt-out 0.002 > /dev/null || { echo "fine run failed"; exit 1; }
col=$(head -1 "$dir/fine/observables.csv" | tr ',' '\n' | grep -n '^dend$' | cut -d: -f1)
min=$(awk -F, -v c="$col" 'NR > 1 && (m == "" || $c + 0 < m) { m = $c + 0; t = $1 } END { printf "%.10f", m }' \
  "$dir/fine/observables.csv")
echo "$stepper rtol $rtol: fine run's closest end beads $min d"
fail=0
for arg in "$@"; do
  case $arg in
    +*) D=$(awk -v m="$min" -v o="${arg#+}" 'BEGIN { printf "%.10f", m + o }') ;;
    *) D=$arg ;;
  esac
  first=$(awk -F, -v c="$col" -v D="$D" 'NR > 1 && $c + 0 < D + 0 { print $1; exit }' "$dir/fine/observables.csv")
  out="$dir/stop-$D"
  "$hf" run "$dir/graze.scene" --out "$out" --dt-out 10 --stop-dend "$D" > /dev/null || { echo "stop run failed"; fail=1; continue; }
  reason=$(sed -n 's/^stop_reason = //p' "$out/run.txt")
  tstop=$(sed -n 's/^t_final = //p' "$out/run.txt")
  if [ -z "$first" ]; then
    echo "  D = $D: no row of the fine run below it (bad threshold)"
    fail=1
    continue
  fi
  ok=$(awk -v a="$tstop" -v b="$first" 'BEGIN { d = a - b; if (d < 0) d = -d; print (d <= 0.05) ? 1 : 0 }')
  echo "  D = $D: stop_reason = $reason at t = $tstop; first fine row below D at t = $first"
  if [ "$reason" != stop_dend ] || [ "$ok" != 1 ]; then fail=1; fi
done
exit $fail
