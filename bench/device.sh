#!/usr/bin/env bash
# Thread scaling of `claymd bench` on a machine with many cores of one speed (a 16-core
# device; this project's 2-core development machine cannot measure it: its two virtual
# CPUs run at different speeds). At most about 10 minutes including the build.
#
# Usage: bench/device.sh [RUN_DIR...]   (from the repository root)
#   THREADS (default "1 2 4 8 16") and OUT (default bench-device) from the environment.
#   RUN_DIR: finished or stopped runs whose last saved state is timed as a loaded sample
#   (`claymd bench --case run --from RUN_DIR`), e.g. runs/default after the built-in default.
#
# Writes OUT/scaling.md (one Markdown table per case: particle-steps per second, speed-up and
# parallel efficiency against one thread) and OUT/raw.jsonl (every `bench --json` line).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
threads=${THREADS:-1 2 4 8 16}
out=${OUT:-bench-device}
mkdir -p "$out"
claymd="$root/target/release/claymd"
[ -x "$claymd" ] || cargo build --release --manifest-path "$root/Cargo.toml"
: > "$out/raw.jsonl"
tlist=${threads// /,}
echo "claymd bench thread scaling, $(nproc) CPUs, $(date -u +%Y-%m-%dT%H:%MZ)" > "$out/scaling.md"
{
  # dense clay columns (1,000 and 10,752 platelets), without and with friction
  "$claymd" bench --json --case clay --threads "$tlist" --steps 200
  "$claymd" bench --json --case clay --threads "$tlist" --steps 200 --set friction.mu=0.5 --set friction.h_f=0.2 \
    | sed 's/"name":"\([^"]*\)"/"name":"\1 +friction"/'
  for d in "$@"; do
    "$claymd" bench --json --case run --from "$d" --threads "$tlist" --steps 500 | sed "s#\"name\":\"\([^\"]*\)\"#\"name\":\"\1 ($d)\"#"
  done
} >> "$out/raw.jsonl"
python3 - "$out/raw.jsonl" >> "$out/scaling.md" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
cases = {}
for r in rows:
    cases.setdefault((r["name"], r["particles"]), []).append(r)
for (name, n), rs in cases.items():
    one = next((r["particle_steps_per_s"] for r in rs if r["threads"] == 1), None)
    print(f"\n{name}, {n:,} particles\n")
    print("| threads | particle-steps/s | speed-up | efficiency |")
    print("|---|---|---|---|")
    for r in sorted(rs, key=lambda r: r["threads"]):
        s = r["particle_steps_per_s"] / one if one else float("nan")
        print(f"| {r['threads']} | {r['particle_steps_per_s']:.3e} | {s:.2f} | {s / r['threads']:.2f} |")
PY
cat "$out/scaling.md"
