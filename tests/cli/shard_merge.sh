#!/usr/bin/env bash
# Sharded grid runs joined by `obstab merge` give the unsharded output byte for byte.
#
# Usage: shard_merge.sh OBSTAB
#
# For every command that takes --shard, on a small grid of 11 x 3 = 33 points (N = 2 and 7 do not
# divide it; with 7 shards of 4 or 5 points most shards start or end inside a speed row): each of
# the N shards written to its own file, merged (the shards given in reverse order), compared with
# cmp against the same command without --shard. The paper's motors and non-paper motors (the small
# IPMSM, the 2.2 kW and the 30 kW induction motors).
set -euo pipefail
obstab=$(realpath "$1")
dir=$(mktemp -d "${TMPDIR:-/tmp}/obstab_shard_XXXXXX")
trap 'rm -rf "$dir"' EXIT
cd "$dir"

small_ipmsm=(--set pmsm.R_s=1.2 --set pmsm.L_d=0.02 --set pmsm.L_q=0.045 --set pmsm.psi_pm=0.38
  --set pmsm.pole_pairs=4 --set pmsm.U_N=400 --set pmsm.I_N=5 --set pmsm.f_N=100 --set pmsm.T_N=16
  --set pmsm.J=0.005)
im_2k2=(--set im.R_s=3.0 --set im.R_r=2.2 --set im.L_m=0.40 --set im.L_s=0.412 --set im.L_r=0.412
  --set im.poles=4 --set im.f_N=50 --set im.U_N=400 --set im.I_N=4.8 --set im.rated_rpm=1430 --set im.P_N=2200)
im_30k=(--set im.R_s=0.10 --set im.R_r=0.07 --set im.L_m=0.030 --set im.L_s=0.0312 --set im.L_r=0.0312
  --set im.poles=4 --set im.f_N=50 --set im.U_N=400 --set im.I_N=55 --set im.rated_rpm=1475 --set im.P_N=30000)

failures=0
cases=0
# check NAME "N..." ARGS...: the command ARGS, unsharded and in each N of shards
check() {
  local name=$1 counts=$2
  shift 2
  "$obstab" -q "$@" > full.csv
  local n k shards
  for n in $counts; do
    shards=()
    for ((k = n; k >= 1; --k)); do
      "$obstab" -q "$@" --shard "$k/$n" --out "shard.$k.csv"
      shards+=("shard.$k.csv")
    done
    "$obstab" -q merge merged.csv "${shards[@]}"
    cases=$((cases + 1))
    if ! cmp -s merged.csv full.csv; then
      echo "FAIL: $name: $n shards merged differ from the unsharded output" >&2
      cmp merged.csv full.csv >&2 || true
      failures=$((failures + 1))
    fi
    rm -f shard.*.csv merged.csv
  done
}

check "pmsm map" "1 2 7" pmsm map --speed-points 11 --current-points 3
check "pmsm map, resistance loop, small IPMSM" "7" "${small_ipmsm[@]}" pmsm map --loop resistance \
  --speed-points 11 --current-points 3
check "pmsm map --mismatch" "1 2 7" pmsm map --mismatch pmsm.L_q=0.1 --speed-points 11 --current-min 0.1 \
  --current-max 1 --current-points 3
check "pmsm map --vary, small IPMSM" "1 2 7" "${small_ipmsm[@]}" pmsm map --vary pmsm.psi_pm=-0.1:0.1:3 \
  --speed-points 11 --current 0.5
check "im map" "1 2 7" im map --speed-points 11 --slip-points 3
check "im map, 2.2 kW" "7" "${im_2k2[@]}" im map --speed-points 11 --slip-points 3
check "im map --mismatch, 2.2 kW" "1 2 7" "${im_2k2[@]}" im map --mismatch im.R_s=0.1 --speed-points 11 --slip-points 3
check "im map --vary, 30 kW" "1 2 7" "${im_30k[@]}" im map --vary im.R_r=-0.2:0.2:3 --speed-points 11

# Progress on a terminal (script(1) gives the run a pseudo-terminal): not the lines per 10 % of a
# log, and whatever the bar drew (after a second, if the run takes that long) erased at the end.
if command -v script > /dev/null; then
  script -qec "'$obstab' pmsm map --speed-points 1000 --current-points 100 --out tty.csv" /dev/null > tty.txt
  cases=$((cases + 1))
  if grep -q ' % (10000 of 100000 points)' tty.txt || ! grep -q '^pmsm map: 100000 operating points' tty.txt ||
    { grep -q 'ETA' tty.txt && ! grep -q $'\r\033\[K' tty.txt; }; then
    echo "FAIL: progress on a terminal:" >&2
    cat -v tty.txt >&2
    failures=$((failures + 1))
  fi
fi

if ((failures > 0)); then
  echo "$failures of $cases checks failed" >&2
  exit 1
fi
echo "$cases checks passed (merges byte-identical to the unsharded output, progress on a terminal)"
