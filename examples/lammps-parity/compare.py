#!/usr/bin/env python3
"""Run LAMMPS and claymd on the parity example and compare them.

Usage (from the repository root, with `lmp` on PATH, e.g. Debian's `lammps` package):
    python3 examples/lammps-parity/compare.py [STEPS] [--claymd PATH] [--lmp PATH]

Compares, at step 0, the potential energy and every particle's force and torque (relative to
the largest force/torque magnitude), and, after STEPS steps (default 200), every particle's
position (minimum image, µm) and quaternion. Prints the worst deviations and exits non-zero
when they exceed 1e-9 relative (step 0) or 1e-6 µm (positions). Standard library only.
"""
import argparse, csv, math, os, shutil, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def read_dump(path):
    frames = {}
    with open(path) as f:
        lines = f.read().split("\n")
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1]); n = int(lines[k + 3])
            box = [tuple(map(float, lines[k + 5 + a].split()[:2])) for a in range(3)]
            cols = lines[k + 8].split()[2:]
            rows = {}
            for line in lines[k + 9:k + 9 + n]:
                vals = line.split()
                d = dict(zip(cols, vals))
                rows[int(d["id"])] = {c: float(v) for c, v in d.items()}
            frames[step] = (box, rows)
            k += 9 + n
        else:
            k += 1
    return frames


def vec(row, names):
    return [row[n] for n in names]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("steps", nargs="?", type=int, default=200)
    ap.add_argument("--claymd", default=os.path.join(HERE, "..", "..", "target", "release", "claymd"))
    ap.add_argument("--lmp", default=shutil.which("lmp") or shutil.which("lmp_serial") or "lmp")
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="claymd-parity-")
    shutil.copy(os.path.join(HERE, "start.data"), work)
    shutil.copy(os.path.join(HERE, "in.gayberne"), work)
    subprocess.run([a.lmp, "-in", "in.gayberne", "-var", "steps", str(a.steps), "-log", "lammps.log"], cwd=work, check=True, stdout=subprocess.DEVNULL)
    out = os.path.join(work, "claymd")
    subprocess.run([a.claymd, "run", os.path.join(HERE, "gayberne.toml"), "--output", out, "--quiet", "--set", f"run.steps={a.steps}"], check=True)
    lmp = read_dump(os.path.join(work, "lammps_dump.lammpstrj"))
    cmd = read_dump(os.path.join(out, "dump.lammpstrj"))
    # energies at step 0 and at the end
    with open(os.path.join(work, "lammps.log")) as f:
        log = f.read().split("\n")
    lmp_pe = {}
    for i, line in enumerate(log):
        if line.split()[:2] == ["Step", "PotEng"]:
            for row in log[i + 1:]:
                w = row.split()
                if not w or not w[0].isdigit():
                    break
                lmp_pe[int(w[0])] = (float(w[1]), float(w[4]))
    with open(os.path.join(out, "thermo.csv")) as f:
        cm_pe = {int(r["step"]): (float(r["pe"]), float(r["etotal"])) for r in csv.DictReader(f)}
    ok = True
    for s in sorted(lmp_pe):
        if s in cm_pe:
            (lp, le), (cp, ce) = lmp_pe[s], cm_pe[s]
            rel = abs(cp - lp) / abs(lp)
            print(f"step {s:5d}: pe LAMMPS {lp:.17g}  claymd {cp:.17g}  rel {rel:.2e};  etotal {le:.12g} / {ce:.12g}")
            if s == 0 and rel > 1e-9:
                ok = False
    _, l0 = lmp[0]; _, c0 = cmd[0]
    fmax = max(math.hypot(*vec(r, ["fx", "fy", "fz"])) for r in l0.values())
    tmax = max(math.hypot(*vec(r, ["tqx", "tqy", "tqz"])) for r in l0.values())
    df = max(math.dist(vec(l0[i], ["fx", "fy", "fz"]), vec(c0[i], ["fx", "fy", "fz"])) for i in l0)
    dt = max(math.dist(vec(l0[i], ["tqx", "tqy", "tqz"]), vec(c0[i], ["tqx", "tqy", "tqz"])) for i in l0)
    print(f"step 0: max |ΔF| = {df:.3e} (max |F| {fmax:.3e}, rel {df / fmax:.2e});  max |Δτ| = {dt:.3e} (max |τ| {tmax:.3e}, rel {dt / tmax:.2e})")
    if df / fmax > 1e-9 or dt / tmax > 1e-9:
        ok = False
    s = a.steps
    box, ln = lmp[s]; _, cn = cmd[s]
    L = [hi - lo for lo, hi in box]
    dx = 0.0; dq = 0.0
    for i in ln:
        d = [cn[i][c] - ln[i][c] for c in "xyz"]
        d = [x - L[k] * round(x / L[k]) for k, x in enumerate(d)]
        dx = max(dx, math.sqrt(sum(x * x for x in d)))
        ql = [ln[i][c] for c in ("c_q[1]", "c_q[2]", "c_q[3]", "c_q[4]")]
        qc = [cn[i][c] for c in ("quatw", "quati", "quatj", "quatk")]
        sign = 1.0 if sum(x * y for x, y in zip(ql, qc)) >= 0 else -1.0
        dq = max(dq, math.sqrt(sum((x - sign * y) ** 2 for x, y in zip(qc, ql))))
    print(f"step {s}: max |Δx| = {dx:.3e} µm, max |Δq| = {dq:.3e}")
    if dx > 1e-6:
        ok = False
    print("PARITY OK" if ok else "PARITY FAILED", f"(work folder {work})")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
