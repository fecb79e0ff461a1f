#!/usr/bin/env bash
# The cost model of sharded runs (docs/scale-out.md): CPU time, not wall time, of
#   1. one run of a pmsm map of M points in one process (verdicts per second per core),
#   2. 20 runs of a 2 x 2 map as a shard (the per-shard overhead: start-up, configuration,
#      output and the metadata line),
#   3. the same map as 2 shards run at the same time on two cores, and their merge (the speed-up
#      2 shards in parallel / 1, from wall time: meaningful only on an otherwise idle machine).
# Usage: shard_scaling.sh OBSTAB [SPEED_POINTS [CURRENT_POINTS]]   (default 2001 x 1000 = 2e6 points)
# Prints the numbers; never run by ctest.
set -euo pipefail
obstab=$(realpath "$1")
ns=${2:-2001}
nc=${3:-1000}
m=$((ns * nc))
dir=$(mktemp -d "${TMPDIR:-/tmp}/obstab_bench_XXXXXX")
trap 'rm -rf "$dir"' EXIT
cd "$dir"
map=(-q --set analysis.threads=1 pmsm map --speed-points "$ns" --current-points "$nc")
cpu() {  # cpu OUTVAR CMD...: user + system seconds of CMD (and its children), via /usr/bin/time
  local var=$1
  shift
  /usr/bin/time -f "%U %S %e" -o time.txt "$@"
  read -r user sys wall < time.txt
  printf -v "$var" "%s" "$(echo "$user + $sys" | bc -l)"
  printf -v "${var}_wall" "%s" "$wall"
}
cpu one "$obstab" "${map[@]}" --out one.csv
cpu tiny bash -c "for i in \$(seq 20); do '$obstab' -q --set analysis.threads=1 pmsm map --speed-points 2 --current-points 2 --shard 1/2 --out tiny.csv; done"
cpu two bash -c "'$obstab' ${map[*]} --shard 1/2 --out s1.csv & '$obstab' ${map[*]} --shard 2/2 --out s2.csv & wait"
cpu merge "$obstab" -q merge merged.csv s1.csv s2.csv
cmp merged.csv one.csv
per_shard=$(echo "$tiny / 20" | bc -l)
rate=$(echo "$m / $one" | bc -l)
printf 'grid: %d points (pmsm map, analysis.threads = 1)\n' "$m"
printf '1 process:   %.3f s CPU (%.2f s wall): %.0f points per CPU second\n' "$one" "$one_wall" "$rate"
printf 'per shard:   %.4f s CPU (start-up, configuration, output of a 4-point shard)\n' "$per_shard"
printf 'shard size for < 1 %% overhead: > %.0f points (100 x overhead x rate)\n' "$(echo "100 * $per_shard * $rate" | bc -l)"
printf '2 shards:    %.3f s CPU together (%.2f s wall); merge %.3f s CPU\n' "$two" "$two_wall" "$merge"
printf 'speed-up 2 shards in parallel / 1 process (wall): %.2fx (CPU ratio %.3f)\n' \
  "$(echo "$one_wall / $two_wall" | bc -l)" "$(echo "$two / $one" | bc -l)"
