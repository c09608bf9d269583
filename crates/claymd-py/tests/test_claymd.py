"""Tests of the claymd Python package (run by `cargo test`, crates/claymd-cli/tests/python.rs,
or by `python3 -m pytest crates/claymd-py/tests` once the package is installed)."""

import os
import shutil
import subprocess

import numpy as np
import pytest

import claymd

# a short staged run of the built-in default (the golden regression's settings):
# prepare, 600 iterations of the isotropic stage, 150 per oedometer target
SHORT = {
    "stage[1].max_steps": 600,
    "stage[1].on_budget": "continue",
    "stage[2].max_steps": 150,
    "stage[2].on_budget": "continue",
    "stage[1].relax_iterations": 100,
    "stage[2].relax_iterations": 50,
    "output.thermo_every": 50,
    "output.dump.every": 500,
}


def short_config():
    """The built-in default with the SHORT settings."""
    cfg = claymd.Config.default()
    for k, v in SHORT.items():
        cfg.set(k, v)
    return cfg


def claymd_bin():
    exe = os.environ.get("CLAYMD_BIN") or shutil.which("claymd")
    if not exe:
        pytest.skip("no claymd binary (set CLAYMD_BIN)")
    return exe


def toml_literal(v):
    return f'"{v}"' if isinstance(v, str) else str(v)


def test_a_config_round_trips_through_set_validate_and_to_toml():
    cfg = claymd.Config.default()
    assert cfg.validate() == []
    cfg.set("friction.mu", 0.5)
    cfg.set("stage[2].targets_kpa", [10, 100])
    cfg.set("friction.cap", "repulsive")
    text = cfg.to_toml()
    assert "mu = 0.5" in text and "targets_kpa = [10.0, 100.0]" in text and 'cap = "repulsive"' in text
    # the resolved text is itself a configuration that validates
    again = claymd.Config.from_toml(text)
    assert again.validate() == []
    assert again.to_toml() == text


def test_bad_values_are_reported_together_with_key_value_and_range(tmp_path):
    cfg = claymd.Config.default()
    cfg.set("integrator.timestep", -1.0)
    cfg.set("friction.mu", -0.5)
    problems = cfg.validate()
    keys = {p["key"] for p in problems}
    assert {"integrator.timestep", "friction.mu"} <= keys, problems
    assert all(p["allowed"] for p in problems)
    with pytest.raises(claymd.ConfigError) as err:
        cfg.to_toml()
    assert {p["key"] for p in err.value.problems} == keys
    with pytest.raises(claymd.ConfigError):
        claymd.run(cfg, tmp_path / "never")
    assert not os.path.exists(tmp_path / "never")


def test_an_unknown_key_or_a_value_of_no_toml_type_is_refused():
    cfg = claymd.Config.default()
    cfg.set("friction.muu", 0.5)
    with pytest.raises(claymd.ConfigError) as err:
        cfg.validate()
    assert "muu" in str(err.value)
    with pytest.raises(TypeError):
        claymd.Config.default().set("friction.mu", object())


def test_a_run_from_python_writes_the_curves_of_the_cli_byte_for_byte(tmp_path):
    exe = claymd_bin()
    cli = tmp_path / "cli"
    args = [exe, "run", "-o", str(cli), "-q", "--threads", "1"]
    for k, v in SHORT.items():
        args += ["--set", f"{k}={toml_literal(v)}"]
    subprocess.run(args, check=True)
    cfg = short_config()
    calls = []
    s = claymd.run(cfg, tmp_path / "py", threads=1, progress=lambda step, total: calls.append((step, total)))
    assert s["reason"] == "completed", s
    assert calls and calls[-1][0] == calls[-1][1] == s["step"]
    for f in ["curves.csv", "thermo.csv", "run.toml", "gaps.csv"]:
        assert (tmp_path / "py" / f).read_bytes() == (cli / f).read_bytes(), f
    # and its outputs read back as arrays
    r = claymd.open_run(tmp_path / "py")
    c = r.curves
    assert len(c["e"]) == 9 and np.all(c["e"] > 0)
    assert np.allclose(c["k0"], c["sigma_h_kpa"] / c["sigma_v_kpa"])
    assert r.complete()
    frames = list(r.frames())
    assert frames[0]["step"] == 0 and frames[0]["position"].shape == (288, 3)
    assert np.allclose(np.linalg.norm(frames[-1]["orientation"], axis=1), 1.0)
    t = r.thermo
    assert t["step"][0] == 0 and t["step"][-1] == s["step"]


def test_an_interrupted_run_resumes_to_the_same_end(tmp_path):
    cfg = short_config()
    cfg.set("output.checkpoint_every", 200)
    whole = claymd.run(cfg, tmp_path / "a", threads=1)

    class Stop(Exception):
        pass

    def stop_at_400(step, total):
        if step >= 400:
            raise Stop()

    # a callback that raises stops the run with a checkpoint, and its error comes through
    with pytest.raises(Stop):
        claymd.run(cfg, tmp_path / "b", threads=1, progress=stop_at_400)
    assert not claymd.run_complete(tmp_path / "b")
    s = claymd.resume(tmp_path / "b", threads=1)
    assert s["step"] == whole["step"]
    for f in ["curves.csv", "thermo.csv"]:
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f


def test_the_vtk_frames_open_in_a_vtk_reader(tmp_path):
    meshio = pytest.importorskip("meshio")
    cfg = short_config()
    cfg.set("output.vtu.every", 500)
    claymd.run(cfg, tmp_path / "v", threads=1)
    pvd = (tmp_path / "v" / "trajectory.pvd").read_text()
    files = [line.split('file="')[1].split('"')[0] for line in pvd.splitlines() if "file=" in line]
    assert files[0] == "vtu/frame_0000000000.vtu" and len(files) >= 3
    first = r = None
    for f in files:
        m = meshio.read(tmp_path / "v" / f)
        assert m.points.shape == (288, 3)
        t = m.point_data["shape_tensor"].reshape(-1, 3, 3)
        # R diag(a, b, c) R^T of a 2.0 x 0.2 um platelet: eigenvalues 0.1, 1, 1 um
        assert np.allclose(np.sort(np.linalg.eigvalsh(t), axis=1), [0.1, 1.0, 1.0])
        n = m.point_data["normal"]
        assert np.allclose(np.einsum("kij,kj->ki", t, n), 0.1 * n)
        r = m
        first = first or m
    assert np.all(r.point_data["coordination"] >= 0)
    assert r.field_data["STEP"][0][0] > first.field_data["STEP"][0][0]


def test_the_gsd_trajectory_opens_in_the_gsd_package(tmp_path):
    hoomd = pytest.importorskip("gsd.hoomd")
    cfg = short_config()
    cfg.set("output.gsd.every", 100)
    claymd.run(cfg, tmp_path / "g", threads=1)
    dump = list(claymd.open_run(tmp_path / "g").frames())
    with hoomd.open(str(tmp_path / "g" / "trajectory.gsd"), "r") as t:
        assert len(t) >= 3
        f0 = t[0]
        assert f0.particles.N == 288 and f0.particles.types == ["1"]
        assert f0.particles.type_shapes == [{"type": "Ellipsoid", "a": 1.0, "b": 1.0, "c": 0.1}]
        # the first frame is the dump's first, about the box centre, in id order
        d = dump[0]
        order = np.argsort(d["id"])
        centre = d["box"].mean(axis=1)
        assert np.allclose(f0.particles.position, d["position"][order] - centre, atol=1e-5)
        assert np.allclose(f0.configuration.box[:3], d["box"][:, 1] - d["box"][:, 0])
        last = t[-1]
        assert last.configuration.step > f0.configuration.step
        assert last.log["claymd/stage"][0] == 3 and last.log["claymd/target_kpa"][0] == 1000.0
        assert np.allclose(np.linalg.norm(last.particles.orientation, axis=1), 1.0, atol=1e-6)
