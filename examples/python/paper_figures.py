#!/usr/bin/env python3
"""Re-draw the paper study's figures from the committed curves (studies/paper/) with matplotlib:
for each loop study (pH 8; pH 4 bracketed), e–log σ'v and K0–σ'v with one colour per μ and
one line style per lattice seed, loading, unloading and reloading as they come.

    pip install ./crates/claymd-py matplotlib
    python3 examples/python/paper_figures.py [STUDY_DIR] [-o OUT_DIR]

Reads only the committed curves.csv files (through claymd.open_run); writes
OUT_DIR/<study>_e_k0.png (default: runs/paper-figures/).
"""
import argparse
import os
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import claymd  # noqa: E402

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
STUDIES = {
    "loops-ph8": "pH 8, 1,000 platelets",
    "loops-ph4-bracketed": "pH 4 (bracketed preparation), 1,000 platelets",
}
STYLES = ["-", "--", ":"]


def runs_of(study):
    """(μ, seed, folder) of every run folder named mu=<μ>_seed=<seed>."""
    out = []
    for name in sorted(os.listdir(study)):
        m = re.fullmatch(r"mu=([0-9.]+)_seed=([0-9]+)", name)
        if m and os.path.exists(os.path.join(study, name, "curves.csv")):
            out.append((float(m.group(1)), int(m.group(2)), os.path.join(study, name)))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("studies", nargs="*", help="study folders (default: the two loop studies)")
    ap.add_argument("-o", "--output", default="runs/paper-figures")
    args = ap.parse_args()
    studies = args.studies or [os.path.join(ROOT, "studies", "paper", s) for s in STUDIES]
    os.makedirs(args.output, exist_ok=True)
    for study in studies:
        runs = runs_of(study)
        if not runs:
            print(f"{study}: no mu=…_seed=… runs, skipped")
            continue
        name = os.path.basename(os.path.normpath(study))
        mus = sorted({mu for mu, _, _ in runs})
        seeds = sorted({seed for _, seed, _ in runs})
        fig, (ax_e, ax_k) = plt.subplots(1, 2, figsize=(11, 4.5))
        for mu, seed, folder in runs:
            c = claymd.open_run(folder).curves
            loaded = c["stage"] == c["stage"].max()  # the oedometer stage
            colour = f"C{mus.index(mu)}"
            style = STYLES[seeds.index(seed) % len(STYLES)]
            label = f"μ = {mu}" if seed == seeds[0] else None
            ax_e.semilogx(c["sigma_v_kpa"][loaded], c["e"][loaded], style, color=colour, marker="o", ms=3, label=label)
            ax_k.semilogx(c["sigma_v_kpa"][loaded], c["k0"][loaded], style, color=colour, marker="o", ms=3, label=label)
        title = STUDIES.get(name, name) + f" (line style: lattice seed {', '.join(map(str, seeds))})"
        ax_e.set(xlabel="σ'v (kPa)", ylabel="void ratio e")
        ax_k.set(xlabel="σ'v (kPa)", ylabel="K0 = σ'h / σ'v", ylim=(0, 1.3))
        for ax in (ax_e, ax_k):
            ax.legend()
        fig.suptitle(title)
        fig.tight_layout()
        out = os.path.join(args.output, f"{name}_e_k0.png")
        fig.savefig(out, dpi=120)
        print(f"→ {out}")


if __name__ == "__main__":
    main()
