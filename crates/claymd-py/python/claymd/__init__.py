"""claymd from Python: configure, run and resume claymd experiments and read their outputs.

The simulation is the claymd Rust library itself (the native module ``claymd._claymd``): a run
started here writes what ``claymd run`` writes, byte for byte. This module adds the readers of
a run folder (``open_run``), which need only numpy (and pandas for ``curves_frame``).

    import claymd
    cfg = claymd.Config.default()
    cfg.set("friction.mu", 0.5)
    assert cfg.validate() == []
    claymd.run(cfg, "runs/mu05", threads=2)
    r = claymd.open_run("runs/mu05")
    r.curves["e"], r.curves["sigma_v_kpa"]
"""

import csv
import os

import numpy as np

from ._claymd import (  # noqa: F401  (re-exported)
    BlowUp,
    ClaymdError,
    Config,
    ConfigError,
    __version__,
    resume,
    run,
    run_complete,
)

__all__ = [
    "BlowUp",
    "ClaymdError",
    "Config",
    "ConfigError",
    "Run",
    "open_run",
    "resume",
    "run",
    "run_complete",
    "__version__",
]


def _read_csv(path):
    """A CSV file of claymd as a dict of numpy arrays, one per column (floats; empty: 0 rows)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    cols = {}
    for k, name in enumerate(header):
        cols[name] = np.array([float(r[k]) for r in body], dtype=np.float64)
    return cols


class Run:
    """The outputs of a run folder (see docs/outputs.md for every column)."""

    def __init__(self, path):
        self.path = os.fspath(path)
        if not os.path.isdir(self.path):
            raise FileNotFoundError(f"{self.path}: not a run folder")

    def _file(self, name):
        p = os.path.join(self.path, name)
        if not os.path.exists(p):
            raise FileNotFoundError(f"{p}: not written by this run")
        return p

    @property
    def curves(self):
        """curves.csv (one row per stage target) as a dict of numpy arrays."""
        return _read_csv(self._file("curves.csv"))

    @property
    def thermo(self):
        """thermo.csv (the time series) as a dict of numpy arrays."""
        return _read_csv(self._file("thermo.csv"))

    @property
    def gaps(self):
        """gaps.csv (gap histograms per target) as a dict of numpy arrays."""
        return _read_csv(self._file("gaps.csv"))

    def curves_frame(self):
        """curves.csv as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        return pd.read_csv(self._file("curves.csv"))

    def complete(self):
        """Whether the run finished every target (or all its steps)."""
        return run_complete(self.path)

    def frames(self):
        """The frames of dump.lammpstrj, one dict at a time: ``step``, ``box`` (lower and upper
        corners, shape (3, 2), µm), and per particle ``id``, ``type``, ``position`` (N, 3),
        ``orientation`` (N, 4: w, i, j, k), ``shape`` (N, 3: full axes, µm) where the dump
        has those columns."""
        with open(self._file("dump.lammpstrj")) as f:
            while True:
                line = f.readline()
                if not line:
                    return
                if not line.startswith("ITEM: TIMESTEP"):
                    continue
                step = int(f.readline())
                f.readline()  # ITEM: NUMBER OF ATOMS
                n = int(f.readline())
                f.readline()  # ITEM: BOX BOUNDS
                box = np.array([[float(v) for v in f.readline().split()[:2]] for _ in range(3)])
                names = f.readline().split()[2:]
                data = np.array([[float(v) for v in f.readline().split()] for _ in range(n)]).reshape(n, len(names))
                col = {name: k for k, name in enumerate(names)}

                def take(keys):
                    if all(k in col for k in keys):
                        return data[:, [col[k] for k in keys]]
                    return None

                frame = {"step": step, "box": box}
                for key, names_ in [
                    ("position", ["x", "y", "z"]),
                    ("orientation", ["quatw", "quati", "quatj", "quatk"]),
                    ("shape", ["shapex", "shapey", "shapez"]),
                ]:
                    v = take(names_)
                    if v is not None:
                        frame[key] = v
                for key in ["id", "type"]:
                    if key in col:
                        frame[key] = data[:, col[key]].astype(np.int64)
                yield frame


def open_run(path):
    """The outputs of the run in the folder ``path`` (a :class:`Run`)."""
    return Run(path)
