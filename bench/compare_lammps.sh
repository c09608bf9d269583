#!/usr/bin/env bash
# Side-by-side throughput of LAMMPS (pair_style gayberne + fix nve/asphere) and claymd on the
# same Gay-Berne disc samples (N = 1,000 and 10,648), on 1 and 2 cores.
# Needs `lmp` (Debian's `lammps` package, or PyPI `lammps`) and, for 2 ranks, `mpirun`.
# Usage: bench/compare_lammps.sh [STEPS]      (run from the repository root; CLAYMD=PATH for another build)
set -euo pipefail
steps=${1:-200}
root=$(cd "$(dirname "$0")/.." && pwd)
claymd="${CLAYMD:-$root/target/release/claymd}"   # CLAYMD=PATH times another build
[ -x "$claymd" ] || cargo build --release --manifest-path "$root/Cargo.toml"
work=$(mktemp -d)
"$claymd" bench --sizes 10,22 --write-data "$work"
cp "$root/bench/in.gb_disc" "$work/"
cd "$work"
lmp_rate() { # ranks data
  local ranks=$1 data=$2 n loop
  if [ "$ranks" = 1 ]; then
    OMP_NUM_THREADS=1 lmp -in in.gb_disc -var data "$data" -var steps "$steps" -log log.$ranks > /dev/null
  else
    OMP_NUM_THREADS=1 mpirun --allow-run-as-root --oversubscribe -np "$ranks" lmp -in in.gb_disc -var data "$data" -var steps "$steps" -log log.$ranks > /dev/null
  fi
  # the last "Loop time of T on P procs for S steps with N atoms"
  loop=$(grep "^Loop time" log.$ranks | tail -1)
  awk -v l="$loop" 'BEGIN { split(l, w, " "); t = w[4]; s = w[9]; n = w[12]; printf "%.3e", n * s / t }'
}
echo "steps per case: $steps (after 20 warm-up steps)"
printf '%-8s %-8s %-22s %-22s %s\n' N cores "LAMMPS particle-steps/s" "claymd particle-steps/s" ratio
for n in 1000 10648; do
  side=$(python3 -c "print(round($n ** (1/3)))")
  for cores in 1 2; do
    l=$(lmp_rate "$cores" "gb_disc_$n.data")
    c=$("$claymd" bench --json --case gay-berne --sizes "$side" --threads "$cores" --steps "$steps" | python3 -c "import json,sys; print('%.3e' % json.loads(sys.stdin.readline())['particle_steps_per_s'])")
    printf '%-8s %-8s %-22s %-22s %.2f\n' "$n" "$cores" "$l" "$c" "$(python3 -c "print($c / $l)")"
  done
done
