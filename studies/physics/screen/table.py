#!/usr/bin/env python3
"""The diagnosis table of studies/physics/README.md, one Markdown row per run folder.

    python3 studies/physics/screen/table.py [--claymd PATH] NAME=DIR ...

Reads each run's curves.csv and gaps.csv and the loop indices of `claymd summary` (the binary
given, else target/release/claymd). Standard library only.
"""
import csv
import subprocess
import sys


def rows_of(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def ff_below(gaps, stage, target, h_nm, col="ff"):
    """Face-face pairs with gap below h_nm at the first visit of (stage, target)."""
    n, seen = 0, None
    for r in gaps:
        key = (r["stage"], float(r["target_kpa"]))
        if key != (stage, target):
            if seen:
                break
            continue
        seen = True
        if float(r["h_hi_nm"]) <= h_nm + 1e-9:
            n += int(r[col])
    return n


def fmt(x, d=3):
    return "–" if x is None or x != x else f"{x:.{d}g}"


def main(argv):
    claymd = "target/release/claymd"
    if argv[:1] == ["--claymd"]:
        claymd, argv = argv[1], argv[2:]
    print("| run | e(0.1) | σ_aa/p' − 1 at 0.1 kPa (largest) | judged max / p' | ff < 10 nm at 0.1 / 10 kPa | ff inside barrier at 0.1 / 10 / 1000 kPa | median nearest ff gap at 0.1 kPa (nm) | stack_max | Δe(10→1000) | C_c last decade | C_s/C_c | K0 at 1000 / at B | ΔΦzz(10→1000) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for arg in argv:
        name, d = arg.rsplit("=", 1)
        rows = rows_of(f"{d}/curves.csv")
        if not rows:
            print(f"| {name} | not converged: no target closed |" + " – |" * 11)
            continue
        gaps = rows_of(f"{d}/gaps.csv")
        p0 = float(rows[0]["target_kpa"])
        iso = max(k for k, r in enumerate(rows) if all(float(x["target_kpa"]) == p0 for x in rows[: k + 1]))
        ri = rows[iso]
        dev = max(abs(float(ri[c]) / p0 - 1.0) for c in ("pxx", "pyy", "pzz"))
        peak = max(float(r.get("judged_max_kpa", "nan")) for r in rows[: iso + 1]) / p0
        oed = rows[iso + 1 :]
        first = lambda t: next((r for r in oed if float(r["target_kpa"]) == t), None)
        last = lambda t: next((r for r in reversed(oed) if float(r["target_kpa"]) == t), None)
        r10, r1000 = first(10.0), last(1000.0)
        s = subprocess.run([claymd, "summary", d], capture_output=True, text=True, check=True).stdout.splitlines()
        summ = dict(zip(s[0].split(","), s[1].split(",")))
        num = lambda k: float(summ[k]) if summ.get(k) else None
        cc, cs = num("cc_last_decade"), num("cs")
        share = lambda r: fmt(float(r["ff_inside_share"]), 2) if r and "ff_inside_share" in r else "–"
        ff10 = ff_below(gaps, r10["stage"], 10.0, 10.0) if r10 else None
        print(
            f"| {name} | {float(ri['e']):.3f} | {dev:.3f} | {fmt(peak)} | {ff_below(gaps, ri['stage'], p0, 10.0)} / {ff10 if ff10 is not None else '–'} "
            f"| {share(ri)} / {share(r10)} / {share(r1000)} | {fmt(float(ri['ff_nearest_p50_nm']), 3) if 'ff_nearest_p50_nm' in ri else '–'} "
            f"| {ri['stack_max']} | {fmt(float(r10['e']) - float(r1000['e']) if r10 and r1000 else None)} | {fmt(cc)} "
            f"| {fmt(cs / cc if cs is not None and cc else None)} | {fmt(float(r1000['k0']) if r1000 else None)} / {fmt(num('k0_b'))} "
            f"| {fmt(float(r1000['phi_zz']) - float(r10['phi_zz']) if r10 and r1000 else None)} |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
