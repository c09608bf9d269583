#!/usr/bin/env python3
"""A small oedometer experiment from Python: the built-in default at μ = 0 and μ = 1, then
e–log σ'v and K0–σ'v of both with matplotlib.

    pip install ./crates/claymd-py matplotlib
    python3 examples/python/oedometer.py [--quick]

--quick cuts every target's budget so that the script ends in about a minute (the curves are
then not converged: a demonstration of the API, not a result).
"""
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import claymd  # noqa: E402

quick = "--quick" in sys.argv
fig, (ax_e, ax_k) = plt.subplots(1, 2, figsize=(10, 4))
for mu in [0.0, 1.0]:
    cfg = claymd.Config.default()
    cfg.set("friction.mu", mu)
    if quick:
        for key, value in [("stage[1].max_steps", 600), ("stage[2].max_steps", 150)]:
            cfg.set(key, value)
        cfg.set("stage[1].on_budget", "continue")
        cfg.set("stage[2].on_budget", "continue")
    out = f"runs/python-oedometer-mu{mu}"
    last = [time.monotonic()]

    def progress(step, total):
        # called every 16 steps: say where the run is once every five seconds
        if time.monotonic() - last[0] >= 5.0:
            last[0] = time.monotonic()
            print(f"{out}: step {step} of at most {total}", flush=True)

    s = claymd.run(cfg, out, force=True, progress=progress)
    print(f"{out}: {s['reason']} after {s['steps_done']} steps, {s['wall_s']:.0f} s")
    c = claymd.open_run(out).curves
    loaded = c["stage"] == 3  # the oedometer stage (curves.csv counts stages from 1)
    ax_e.semilogx(c["sigma_v_kpa"][loaded], c["e"][loaded], "o-", label=f"μ = {mu}")
    ax_k.semilogx(c["sigma_v_kpa"][loaded], c["k0"][loaded], "o-", label=f"μ = {mu}")
title = "pH 8, 288 platelets" + (" (--quick: not converged)" if quick else "")
ax_e.set(xlabel="σ'v (kPa)", ylabel="void ratio e", title=title)
ax_k.set(xlabel="σ'v (kPa)", ylabel="K0 = σ'h / σ'v", title=title)
for ax in (ax_e, ax_k):
    ax.legend()
fig.tight_layout()
fig.savefig("runs/python-oedometer.png", dpi=120)
print("→ runs/python-oedometer.png")
