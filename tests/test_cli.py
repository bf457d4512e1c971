"""python -m rotor_sim simulate: outputs, defaults and every bad input."""

import json
import math

import numpy as np
import pytest

from rotor_sim.output import read_samples


def test_simulate_writes_npz_with_metadata(cli, tmp_path):
    out = tmp_path / "run.npz"
    r = cli(
        "simulate",
        "--case",
        "2",
        "--bearing",
        "uncavitated",
        "--duration",
        "0.5",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    with np.load(out, allow_pickle=False) as z:
        for name in ("t", "xc", "yc", "xj", "yj"):
            assert z[name].shape == (1001,)  # t = 0 and 2000 samples/s (dt 1e-4 -> every 5th step)
        meta = json.loads(str(z["metadata"]))
        assert float(z["speed"]) == 100.0
        t = z["t"]
    assert meta["case"] == 2 and meta["bearing"] == "uncavitated"
    assert meta["params"]["mass"] == 1.5 and meta["params"]["supply_pressure"] == 2.0e5
    assert meta["dt"] == 1e-4 and meta["sample_rate"] == pytest.approx(2000.0)
    assert np.allclose(np.diff(t), 5e-4, rtol=0, atol=1e-12)


def test_simulate_csv_round_trip_and_overrides(cli, tmp_path):
    out = tmp_path / "run.csv"
    r = cli(
        "simulate",
        "--case",
        "3",
        "--bearing",
        "cavitated",
        "--duration",
        "0.01",
        "--dt",
        "1e-4",
        "--sample-rate",
        "5000",
        "--set",
        "unbalance=2e-5",
        "--set",
        "speed=20",
        "--out",
        str(out),
    )
    assert r.returncode == 0, r.stderr
    cols, meta = read_samples(out)
    assert len(cols["t"]) == 51
    assert meta["params"]["unbalance"] == 2e-5 and meta["params"]["speed"] == 20.0
    assert cols["omega"][0] == pytest.approx(2 * math.pi * 20)


def test_params_file(cli, tmp_path):
    pf = tmp_path / "p.yaml"
    pf.write_text(
        "simulator:\n  ros__parameters:\n    mass: 2.5\n    initial:\n      yj: -2.0e-6\n"
    )
    out = tmp_path / "run.npz"
    r = cli(
        "simulate", "--case", "2", "--duration", "0.01", "--params", str(pf), "--out", str(out)
    )
    assert r.returncode == 0, r.stderr
    _, meta = read_samples(out)
    assert meta["params"]["mass"] == 2.5 and meta["params"]["initial.yj"] == -2.0e-6


BAD = [
    (["--case", "7"], "case"),
    (["--case", "2", "--bearing", "half"], "bearing"),
    (["--case", "2", "--set", "colour=3"], "colour"),
    (["--case", "2", "--set", "mass=0"], "mass"),
    (["--case", "2", "--set", "stiffness=-4"], "stiffness"),
    (["--case", "2", "--set", "clearance=0"], "clearance"),
    (["--case", "2", "--set", "viscosity=-1"], "viscosity"),
    (["--case", "2", "--set", "journal_radius=0"], "journal_radius"),
    (["--case", "2", "--set", "bearing_length=-0.1"], "bearing_length"),
    (["--case", "2", "--dt", "0"], "--dt"),
    (["--case", "2", "--dt", "-1e-4"], "--dt"),
    (["--case", "2", "--set", "initial.xj=3.2e-5"], "eccentricity"),
    (["--case", "2", "--set", "mass"], "NAME=VALUE"),
    (["--case", "2", "--set", "mass=heavy"], "mass"),
    (["--case", "2", "--sample-rate", "3000"], "sample_rate"),
]


@pytest.mark.parametrize("args,field", BAD, ids=[b[1] + str(i) for i, b in enumerate(BAD)])
def test_bad_input_is_one_clear_line(cli, tmp_path, args, field):
    out = tmp_path / "bad.npz"
    r = cli("simulate", *args, "--duration", "0.01", "--out", str(out))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert field in lines[0]
    assert "Traceback" not in r.stderr
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []


def test_journal_contact_stops_with_time_and_eps_and_no_nan(cli, tmp_path):
    # The exact model never reaches eps = 1 (the squeeze term grows as
    # (1-eps^2)^-2.5), but a step too coarse for the stiff film near the wall
    # does: Simulation 2 cavitated at the Table's 1e-3 s overshoots within 1 s.
    out = tmp_path / "hit.npz"
    r = cli(
        "simulate", "--case", "2", "--bearing", "cavitated", "--duration", "1", "--out", str(out)
    )
    assert r.returncode == 3
    assert "wall" in r.stderr and "t = " in r.stderr and "epsilon = " in r.stderr
    assert "Traceback" not in r.stderr
    cols, meta = read_samples(out)
    assert meta["status"] == "stopped"
    for v in cols.values():
        assert np.all(np.isfinite(v))
    eps = np.hypot(cols["xj"], cols["yj"]) / meta["params"]["clearance"]
    assert eps.max() < 1.0
    assert meta["error"]["time"] < 1.0 and 0.9 < meta["error"]["eccentricity"] < 1.0


def test_ros2_run_shim_runs_the_installed_executable(tmp_path):
    import shutil
    import subprocess

    ros2 = shutil.which("ros2")
    assert ros2, "setup.sh provides ros2 (the real one or the run-only shim)"
    out = tmp_path / "r.npz"
    r = subprocess.run(
        [
            ros2,
            "run",
            "rotor_sim",
            "rotor_sim",
            "simulate",
            "--case",
            "1",
            "--duration",
            "0.01",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    assert out.exists()
    r = subprocess.run(
        [ros2, "run", "rotor_sim", "no_such_exe"], capture_output=True, text=True, timeout=60
    )
    assert r.returncode != 0


def test_analyze_simulation_output_reports_whirl(cli, tmp_path):
    out = tmp_path / "c2.npz"
    assert cli("simulate", "--case", "2", "--duration", "12", "--out", str(out)).returncode == 0
    r = cli("analyze", str(out))
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["planes"]["journal"]["final_state"] == "oil_whirl"
    w = rep["planes"]["journal"]["windows"][-1]
    assert w["sub_ratio"] == pytest.approx(0.5, abs=0.02)
    assert rep["config"]["natural_frequency"] == pytest.approx(
        259.9, abs=0.05
    )  # from the file's m, k
    assert "NaN" not in r.stdout


def test_analyze_accepts_a_users_own_signal(cli, tmp_path):
    fs, f = 4000.0, 30.0
    t = np.arange(int(5 * fs)) / fs
    phase = np.mod(2 * np.pi * f * t, 2 * np.pi)
    x = 3e-6 * np.cos(2 * np.pi * f * t - 1.0)
    y = 3e-6 * np.sin(2 * np.pi * f * t - 1.0)
    p = tmp_path / "mine.npz"
    np.savez(p, t=t, x=x, y=y, phase=phase, speed=np.array(f))
    r = cli("analyze", str(p), "--summary")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["planes"]["signal"]["final_state"] == "none"
    r = cli("analyze", str(p))
    w = json.loads(r.stdout)["planes"]["signal"]["windows"][-1]
    assert w["forward_1x"] == pytest.approx(3e-6, rel=1e-3)
    assert w["phase_1x_x"] == pytest.approx(np.degrees(1.0), abs=0.1)  # x = A cos(theta - 1 rad)


@pytest.mark.parametrize("content", [b"not a zip", None])
def test_analyze_bad_file_is_one_line(cli, tmp_path, content):
    p = tmp_path / "bad.npz"
    if content is not None:
        p.write_bytes(content)
    r = cli("analyze", str(p))
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
