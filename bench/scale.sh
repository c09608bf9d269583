#!/usr/bin/env bash
# Scale table of `claymd bench`: time per particle-step, memory per platelet and one
# neighbour-list build, for N = 288 … 1e6 platelets, dense clay columns and the Gay-Berne
# lattice, each size in its own process (so that its peak memory is its own).
# Usage: bench/scale.sh [THREADS [SIZES]]   (run from the repository root; default 2 threads,
# sizes 288,1000,10648,100000,1000000). Prints one Markdown table per case.
set -euo pipefail
threads=${1:-2}
sizes=${2:-288,1000,10648,100000,1000000}
root=$(cd "$(dirname "$0")/.." && pwd)
claymd="$root/target/release/claymd"
[ -x "$claymd" ] || cargo build --release --manifest-path "$root/Cargo.toml"
for case in clay gay-berne; do
  echo
  echo "case: $case, $threads thread(s)"
  echo
  echo "| N | steps | ns per particle-step | particle-steps/s | peak memory (MiB) | memory per platelet (KiB) | one neighbour build (ms) | listed pairs per particle |"
  echo "|---|---|---|---|---|---|---|---|"
  for n in ${sizes//,/ }; do
    # about 2e7 particle-steps per size (at least 20 steps)
    steps=$(( 20000000 / n )); [ "$steps" -ge 20 ] || steps=20; [ "$steps" -le 2000 ] || steps=2000
    "$claymd" bench --json --case "$case" --particles "$n" --threads "$threads" --steps "$steps" | python3 -c '
import json, sys
d = json.loads(sys.stdin.readline())
n = d["particles"]
print("| {:,} | {} | {:.0f} | {:.3e} | {:.0f} | {:.2f} | {:.2f} | {:.2f} |".format(
    n, d["steps"], d["ns_per_particle_step"], d["particle_steps_per_s"], d["peak_rss_bytes"] / 2**20,
    d["peak_rss_bytes"] / n / 1024, 1e3 * d["neighbor_build_s"], d["listed_pairs_per_particle"]))'
  done
done
