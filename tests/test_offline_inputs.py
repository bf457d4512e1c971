"""Offline commands on bad input: one line and a non-zero exit, never a traceback, never a silent success.

One table, :data:`CASES`: each row builds an input, runs ``python -m rotor_sim`` on it (``analyze``,
``bag info`` or ``bag repair``) and names the exit code and a fragment of the message expected.
The convention (see ``cli.main``): 2 = bad input, one line ``rotor_sim <cmd>: error: ...``;
1 = ``bag info`` found a damaged bag (JSON on stdout, one line on stderr); 0 = success.
A few good inputs are in the table too, so the checks are known not to refuse valid files.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np
import pytest
import yaml

from conftest import run_cli

FS, F = 4000.0, 30.0  # sample rate and shaft speed of the synthetic signals, Hz
N = 4000  # 1 s: one analysis window


# -- inputs --------------------------------------------------------------------------------------
def signal_arrays(n: int = N) -> dict[str, np.ndarray]:
    """A valid ``t, x, y, phase, speed`` signal (a 1X orbit of 3 um)."""
    t = np.arange(n) / FS
    return {
        "t": t,
        "x": 3e-6 * np.cos(2 * np.pi * F * t - 1.0),
        "y": 3e-6 * np.sin(2 * np.pi * F * t - 1.0),
        "phase": np.mod(2 * np.pi * F * t, 2 * np.pi),
        "speed": np.array(F),
    }


def simulate_arrays(n: int = N, speed: float = F) -> dict[str, np.ndarray]:
    """The layout ``simulate`` writes: t, xc, yc, xj, yj, theta, metadata (JSON string) and speed."""
    s = signal_arrays(n)
    meta = {
        "case": 2,
        "params": {"mass": 1.0, "stiffness": 2.0e6, "clearance": 1e-4, "speed": speed},
    }
    return {
        "t": s["t"],
        "xc": s["x"],
        "yc": s["y"],
        "xj": 0.5 * s["x"],
        "yj": 0.5 * s["y"],
        "theta": 2 * np.pi * speed * s["t"],
        "metadata": np.array(json.dumps(meta)),
        "speed": np.array(speed),
    }


Maker = Callable[[Path], Path]


def npz(base: Callable[[], dict], **change) -> Maker:
    """An ``.npz`` of ``base()`` with arrays replaced (a callable gets the base array), or removed (None)."""

    def make(d: Path) -> Path:
        arrays = base()
        for k, v in change.items():
            if v is None:
                arrays.pop(k, None)
            else:
                arrays[k] = v(arrays[k]) if callable(v) else v
        p = d / "x.npz"
        np.savez(p, **arrays)  # allow_pickle=True (the default): object arrays are written pickled
        return p

    return make


def sig(**change) -> Maker:
    return npz(signal_arrays, **change)


def sim(**change) -> Maker:
    return npz(simulate_arrays, **change)


def raw(name: str, data: bytes | Callable[[], bytes]) -> Maker:
    def make(d: Path) -> Path:
        p = d / name
        p.write_bytes(data() if callable(data) else data)
        return p

    return make


def valid_npz_bytes(compressed: bool = False) -> bytes:
    import io

    buf = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buf, **signal_arrays())
    return buf.getvalue()


def corrupt_member() -> bytes:
    """A compressed ``.npz`` with bytes in the middle of its data flipped (deflate or CRC error)."""
    b = bytearray(valid_npz_bytes(compressed=True))
    mid = len(b) // 2
    b[mid : mid + 16] = bytes(x ^ 0xFF for x in b[mid : mid + 16])
    return bytes(b)


def zip_members(members: dict[str, bytes]) -> Maker:
    """A zip named ``.npz`` holding the given members verbatim."""

    def make(d: Path) -> Path:
        p = d / "x.npz"
        with zipfile.ZipFile(p, "w") as zf:
            for name, data in members.items():
                zf.writestr(name, data)
        return p

    return make


def npy_as_npz(d: Path) -> Path:
    p = d / "x.npz"
    with open(p, "wb") as fh:
        np.save(fh, np.arange(10.0))
    return p


def directory(name: str) -> Maker:
    def make(d: Path) -> Path:
        (d / name).mkdir()
        return d / name

    return make


def missing(d: Path) -> Path:
    return d / "nothing_here.npz"


def swap(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a[10], a[11] = a[11], a[10]
    return a


def with_nan(i: int = 100) -> Callable[[np.ndarray], np.ndarray]:
    def change(a: np.ndarray) -> np.ndarray:
        a = a.copy()
        a[i] = np.nan
        return a

    return change


def two_d(a: np.ndarray) -> np.ndarray:
    return a.reshape(-1, 2)


def as_objects(a: np.ndarray) -> np.ndarray:
    return a.astype(object)


def meta_text(text: str | bytes | np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    return lambda _a: np.asarray(text)


def meta_params(**params) -> Callable[[np.ndarray], np.ndarray]:
    return meta_text(json.dumps({"params": params}))


# bags: made from the shared helper, then damaged
def good_bag(d: Path) -> Path:
    from test_bag import write_bag

    return write_bag(d / "bag", n=40)


def cut_mcap(n: int) -> Maker:
    def make(d: Path) -> Path:
        data = next(good_bag(d).glob("*.mcap")).read_bytes()
        p = d / "cut.mcap"
        p.write_bytes(data[:n])
        return p

    return make


def readme_as_mcap(d: Path) -> Path:
    p = d / "README.mcap"
    p.write_text("# rotor_sim\n\nA README, renamed.\n")
    return p


def random_mcap(d: Path) -> Path:
    p = d / "random.mcap"
    p.write_bytes(np.random.default_rng(3).bytes(100))
    return p


def garbage_metadata(d: Path) -> Path:
    b = good_bag(d)
    (b / "metadata.yaml").write_bytes(np.random.default_rng(4).bytes(300))
    return b


def no_listed_files(d: Path) -> Path:
    b = good_bag(d)
    meta = yaml.safe_load((b / "metadata.yaml").read_text())
    meta["rosbag2_bagfile_information"]["relative_file_paths"] = []
    (b / "metadata.yaml").write_text(yaml.safe_dump(meta))
    return b


def directory_named_mcap(d: Path) -> Path:
    b = good_bag(d)
    (b / "zz_extra.mcap").mkdir()
    return b


def empty_dir(d: Path) -> Path:
    (d / "bag").mkdir()
    return d / "bag"


# -- the table ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    id: str
    make: Maker
    code: int
    fragment: str  # in stderr when code != 0; in stdout (the JSON) when code == 0
    command: str = "analyze"  # or "info", "repair"
    messages: int | None = None  # messages the bag JSON must report (silent data loss check)
    leaves_output: bool = False  # a repair that fails part-way closes the bag it was writing


CASES: list = [
    # files that are not an .npz archive
    Case("empty-file", raw("x.npz", b""), 2, "empty file"),
    Case(
        "random-bytes",
        raw("x.npz", lambda: np.random.default_rng(1).bytes(500)),
        2,
        "not an .npz file",
    ),
    Case("PK-but-not-zip", raw("x.npz", b"PK" + b"\x01" * 200), 2, "not an .npz file"),
    Case(
        "zip-header-then-garbage",
        raw("x.npz", b"PK\x03\x04" + b"\x00" * 200),
        2,
        "not a readable .npz",
    ),
    Case(
        "empty-zip-end-record-then-garbage",
        raw("x.npz", b"PK\x05\x06garbage"),
        2,
        "not a readable .npz",
    ),
    Case(
        "truncated-npz", raw("x.npz", lambda: valid_npz_bytes()[:5000]), 2, "not a readable .npz"
    ),
    Case("corrupt-member", raw("x.npz", corrupt_member), 2, "is unreadable"),
    Case("npy-renamed-npz", npy_as_npz, 2, "a single .npy array"),
    Case("directory-named-npz", directory("d.npz"), 2, "cannot read"),
    Case("no-such-file", missing, 2, "no such file"),
    Case("csv-given", raw("run.csv", b"t,x\n0,1\n"), 2, "unknown file type '.csv'"),
    Case(
        "member-not-npy",
        zip_members(
            {"t.npy": b"hello", "x.npy": b"", "y.npy": b"", "phase.npy": b"", "speed.npy": b""}
        ),
        2,
        "is not a numpy array",
    ),
    Case(
        "member-bad-npy-header",
        zip_members(
            {
                f"{k}.npy": b"\x93NUMPY\x01\x00\x10\x00{'descr': junk}\n"
                for k in ("t", "x", "y", "phase", "speed")
            }
        ),
        2,
        "is unreadable",
    ),
    # arrays missing
    Case("no-arrays", npz(dict), 2, "expected arrays"),
    Case("only-t-and-x", sig(y=None, phase=None), 2, "expected arrays"),
    Case("no-speed", sig(speed=None), 2, "need a 'speed'"),
    # metadata
    Case(
        "metadata-not-json",
        sim(metadata=meta_text("{not json")),
        2,
        "array 'metadata' is not valid JSON",
    ),
    Case(
        "metadata-json-list",
        sim(metadata=meta_text("[1, 2]")),
        2,
        "must be a JSON object, got list",
    ),
    Case(
        "metadata-params-list",
        sim(metadata=meta_text('{"params": [1]}')),
        2,
        "'params' in array 'metadata'",
    ),
    Case("metadata-not-utf8", sim(metadata=meta_text(b"\xff\xfe{")), 2, "not UTF-8"),
    Case(
        "metadata-numbers", sim(metadata=meta_text(np.arange(3.0))), 2, "must be one JSON string"
    ),
    Case(
        "metadata-mass-text",
        sim(metadata=meta_params(mass="heavy", stiffness=1e6)),
        2,
        "metadata params.mass must be a number",
    ),
    Case(
        "metadata-stiffness-negative",
        sim(metadata=meta_params(mass=1.0, stiffness=-1e6)),
        2,
        "params.stiffness must be a finite number > 0",
    ),
    Case(
        "metadata-clearance-nan",
        sim(metadata=meta_text('{"params": {"clearance": NaN}}')),
        2,
        "params.clearance must be a finite number > 0, got nan",
    ),
    # speed (t, x, y, phase layout)
    Case("speed-text", sig(speed=np.array("fast")), 2, "array 'speed' (Hz) must be one number"),
    Case("speed-nan", sig(speed=np.array(np.nan)), 2, "must be a finite number > 0, got nan"),
    Case("speed-negative", sig(speed=np.array(-30.0)), 2, "must be a finite number > 0, got -30"),
    Case("speed-zero", sig(speed=np.array(0.0)), 2, "must be a finite number > 0, got 0"),
    Case("speed-inf", sig(speed=np.array(np.inf)), 2, "must be a finite number > 0, got inf"),
    Case("speed-two-values", sig(speed=np.array([30.0, 31.0])), 2, "must be one number"),
    # the arrays themselves
    *[
        Case(f"2d-{k}", sig(**{k: two_d}), 2, f"array '{k}' must be 1-D")
        for k in ("t", "x", "y", "phase")
    ],
    Case(
        "nan-in-t",
        sig(t=with_nan()),
        2,
        "array 't' holds 1 non-finite value (the first, nan, at index 100)",
    ),
    Case(
        "inf-in-x",
        sig(x=lambda a: np.where(np.arange(len(a)) == 7, np.inf, a)),
        2,
        "array 'x' holds 1 non-finite",
    ),
    Case(
        "object-array",
        sig(x=as_objects),
        2,
        "array 'x' is unreadable (Object arrays cannot be loaded",
    ),
    Case("string-array", sig(y=lambda a: a.astype(str)), 2, "array 'y' holds text"),
    Case("complex-x", sig(x=lambda a: a + 1j * a), 2, "array 'x' holds complex numbers"),
    Case("bool-phase", sig(phase=lambda a: a > 1), 2, "array 'phase' holds booleans"),
    Case(
        "x-shorter",
        sig(x=lambda a: a[:-1]),
        2,
        "arrays differ in length (t 4000, x 3999, y 4000, phase 4000)",
    ),
    Case("phase-longer", sig(phase=lambda a: np.append(a, 0.0)), 2, "arrays differ in length"),
    Case("t-shorter", sig(t=lambda a: a[:100]), 2, "arrays differ in length"),
    Case("t-swapped", sig(t=swap), 2, "sample times 't' must increase; t[11]"),
    Case(
        "t-constant",
        sig(t=lambda a: np.zeros_like(a)),
        2,
        "sample times 't' must increase; t[1] = 0 s",
    ),
    Case("t-huge", sig(t=lambda a: a + 1e300), 2, "must increase"),  # 1e300 + dt == 1e300
    Case("t-beyond-int64-ns", sig(t=lambda a: a * 1e3 + 1e12), 2, "must lie within"),
    Case(
        "zero-length-arrays",
        npz(lambda: {k: np.zeros(0) for k in ("t", "x", "y", "phase")} | {"speed": np.array(F)}),
        2,
        "0 samples; at least 2",
    ),
    Case("one-sample", npz(lambda: signal_arrays(1)), 2, "1 sample; at least 2"),
    # the simulate layout
    Case(
        "sim-xj-shorter",
        sim(xj=lambda a: a[:-5]),
        2,
        "arrays differ in length (t 4000, xc 4000, yc 4000, xj 3995",
    ),
    Case("sim-theta-longer", sim(theta=lambda a: np.append(a, 1.0)), 2, "theta 4001"),
    Case("sim-nan-yc", sim(yc=with_nan(3)), 2, "array 'yc' holds 1 non-finite"),
    Case("sim-nan-theta", sim(theta=with_nan(3)), 2, "array 'theta' holds 1 non-finite"),
    Case("sim-2d-xc", sim(xc=two_d), 2, "array 'xc' must be 1-D"),
    Case(
        "sim-speed-nan",
        sim(speed=np.array(np.nan)),
        2,
        "array 'speed' (Hz) must be a finite number >= 0",
    ),
    Case(
        "sim-no-theta-speed-zero",
        npz(lambda: simulate_arrays(speed=0.0), theta=None),
        2,
        "no 'theta' array",
    ),
    Case(
        "sim-no-theta-no-speed",
        npz(lambda: simulate_arrays(), theta=None, speed=None, metadata=np.array("{}")),
        2,
        "no 'theta' array",
    ),
    # good inputs: the checks refuse none of them
    Case("ok-signal", sig(), 0, '"signal"'),
    Case(
        "ok-signal-int16-counts",
        sig(
            x=lambda a: (a * 1e9).astype(np.int16),  # ADC counts, not m
            y=lambda a: (a * 1e9).astype(np.int16),
        ),
        0,
        '"signal"',
    ),
    Case("ok-simulate-layout", sim(), 0, '"journal"'),
    Case("ok-simulate-shaft-at-rest", npz(lambda: simulate_arrays(speed=0.0)), 0, '"journal"'),
    Case("ok-simulate-no-metadata", sim(metadata=None, speed=None), 0, '"journal"'),
]

# .mcap inputs, for each of the three commands
MCAP = "not an MCAP file"
for cmd, eight, garbage_meta, unlisted in [
    ("analyze", (2, "no readable probe blocks"), (0, '"disc"'), (0, '"disc"')),
    (
        "info",
        (1, "is damaged"),
        (1, "unreadable metadata.yaml"),
        (1, "metadata.yaml lists files []"),
    ),
    ("repair", (2, "no readable message to repair"), (0, '"messages": 44'), (0, '"messages": 44')),
]:
    CASES += [
        Case(f"{cmd}-mcap-cut-to-7-bytes", cut_mcap(7), 2, MCAP, cmd),
        Case(f"{cmd}-mcap-cut-to-8-bytes", cut_mcap(8), *eight, cmd),
        Case(f"{cmd}-readme-renamed-mcap", readme_as_mcap, 2, MCAP, cmd),
        Case(f"{cmd}-random-100-bytes-mcap", random_mcap, 2, MCAP, cmd),
        Case(f"{cmd}-empty-mcap", raw("empty.mcap", b""), 2, "empty file", cmd),
        Case(
            f"{cmd}-garbage-metadata-yaml",
            garbage_metadata,
            *garbage_meta,
            cmd,
            messages=44 if cmd != "analyze" else None,
        ),
        Case(
            f"{cmd}-metadata-lists-no-files",
            no_listed_files,
            *unlisted,
            cmd,
            messages=44 if cmd != "analyze" else None,
        ),
        # a directory that happens to be named *.mcap is not a file of the bag: ignored, nothing lost
        Case(
            f"{cmd}-directory-named-mcap-in-bag",
            directory_named_mcap,
            0,
            "disc" if cmd == "analyze" else "/rig/probes/disc",
            cmd,
            messages=44 if cmd != "analyze" else None,
        ),
        Case(f"{cmd}-empty-directory", empty_dir, 2, "no .mcap files", cmd),
    ]

XFAIL: dict[str, str] = {}


def argv(case: Case, path: Path, d: Path) -> list[str]:
    if case.command == "analyze":
        return ["analyze", str(path), "--summary"]
    if case.command == "info":
        return ["bag", "info", str(path)]
    return ["bag", "repair", str(path), "--out", str(d / "repaired")]


PARAMS = [
    pytest.param(c, id=c.id, marks=[pytest.mark.xfail(reason=XFAIL[c.id], strict=True)])
    if c.id in XFAIL
    else pytest.param(c, id=c.id)
    for c in CASES
]


@pytest.mark.parametrize("case", PARAMS)
def test_offline_input(case: Case, tmp_path: Path) -> None:
    path = case.make(tmp_path)
    r = run_cli(*argv(case, path, tmp_path), timeout=120)
    out, err = r.stdout, r.stderr
    assert "Traceback" not in err, err
    assert r.returncode == case.code, f"exit {r.returncode}, expected {case.code}\nstderr: {err}"
    lines = err.strip().splitlines()
    if case.code == 0:
        assert case.fragment in out, out[:2000]
        json.loads(out)  # the whole report, not a partial one
        assert not any("error:" in line for line in lines), err
    else:
        assert len(lines) == 1, f"stderr is {len(lines)} lines:\n{err}"
        assert case.fragment in err, err
        prefix = {
            "analyze": "rotor_sim analyze: error: ",
            "info": "rotor_sim bag: error: ",
            "repair": "rotor_sim bag: error: ",
        }[case.command]
        if case.code == 1:
            assert lines[0].startswith(f"bag info: {path} is damaged: "), err
            json.loads(out)
        else:
            assert lines[0].startswith(prefix), err
            assert out == "", out  # nothing that looks like a result
    if case.messages is not None:
        assert json.loads(out)["messages"] == case.messages, out[:2000]
    if case.command == "repair" and case.code != 0 and not case.leaves_output:
        assert not (tmp_path / "repaired").exists(), "a failed repair leaves no output behind"
