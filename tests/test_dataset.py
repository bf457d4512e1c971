"""Labelled corpora (``python -m rotor_sim dataset``): determinism, local vs Dask, resume, the
manifest against the bags' bytes, spec errors, and the shipped baseline spec.

The reference numbers come from the spec itself and the documented stream format, not from
the code's output: 20 blocks per simulated second (README, publish_rate), events applied at
the RK4 step nearest their time (``round(t/dt)``, dt = 1e-4 s for case 4), a dropout losing
the whole blocks it covers, the drawn values inside the ranges the spec declares.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import shutil
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

import rotor_sim
from rotor_sim import dataset, scenario
from rotor_sim.cli import main
from rotor_sim.labels import read_labels

BLOCKS_PER_S = 20  # the simulator's default publish_rate (README, simulator parameters)
DT = 1e-4  # case 4's RK4 step (Table 1, config/table1.yaml)

SPEC = {
    "name": "tiny",
    "seed": 11,
    "groups": [
        {
            "template": "blade_loss",
            "count": 2,
            "draw": {
                "duration": 2.0,
                "overrides.speed": {"uniform": [28.0, 34.0]},
                "probe.noise_rms": {"loguniform": [1.0e-8, 1.0e-7]},
                "events.blade_loss.at": {"uniform": [0.5, 1.5]},
                "events.blade_loss.set.unbalance": {"uniform": [2.0e-5, 4.0e-5]},
            },
        },
        {
            "name": "healthy",
            "count": 1,
            "template": {"case": 4, "bearing": "cavitated", "duration": 2.0, "events": []},
            "draw": {"overrides.speed": {"choice": [30.0, 32.0]}},
        },
        {
            "name": "dropout",
            "count": 1,
            "template": {
                "case": 4,
                "bearing": "cavitated",
                "duration": 2.0,
                "events": [
                    {"name": "loss", "kind": "sensor", "at": 0.5, "end": 0.7, "sensor": "dropout"}
                ],
            },
            "draw": {"events.loss.plane": "journal"},
        },
    ],
}


def write_spec(path: Path, spec: dict) -> Path:
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


def tree(d: Path) -> dict[str, bytes]:
    """Every file under ``d`` (relative path -> bytes)."""
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def spec_file(tmp_path_factory) -> Path:
    return write_spec(tmp_path_factory.mktemp("spec") / "tiny.yaml", SPEC)


@pytest.fixture(scope="module")
def reference(spec_file, tmp_path_factory) -> Path:
    """The tiny corpus made in this process, one item after the other."""
    out = tmp_path_factory.mktemp("ref") / "corpus"
    dataset.generate(dataset.load_spec(spec_file), out, jobs=1)
    return out


def test_same_spec_and_seed_give_identical_bytes(spec_file, reference, tmp_path):
    again = tmp_path / "again"
    dataset.generate(dataset.load_spec(spec_file), again, jobs=1)
    assert tree(again) == tree(reference)
    names = sorted(tree(reference))
    assert "manifest.json" in names and "manifest.csv" in names
    assert not any(".partial" in n for n in names)


def test_jobs_2_equals_jobs_1(cli, spec_file, reference, tmp_path):
    res = cli("dataset", str(spec_file), "--out", str(tmp_path / "j2"), "--jobs", "2")
    assert res.returncode == 0, res.stderr
    assert tree(tmp_path / "j2") == tree(reference)


def test_dask_local_cluster_equals_local(spec_file, reference, tmp_path):
    from distributed import LocalCluster

    spec = dataset.load_spec(spec_file)
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        # workers on this machine write into the corpus directly ...
        corpus = dataset.generate(spec, tmp_path / "dask", scheduler=cluster.scheduler_address)
        # ... workers elsewhere send their bags' bytes to the client
        sent = dataset.generate(
            spec, tmp_path / "sent", scheduler=cluster.scheduler_address, share_disk=False
        )
    assert corpus.made == sent.made == 4
    assert tree(tmp_path / "dask") == tree(reference)
    assert tree(tmp_path / "sent") == tree(reference)


def test_dask_tasks_of_several_items_make_the_same_corpus(
    spec_file, reference, tmp_path, monkeypatch
):
    from distributed import LocalCluster

    # one Dask task per group of items (dataset.task_groups); groups of three here (the last
    # one short)
    monkeypatch.setattr(
        dataset,
        "task_groups",
        lambda tasks, workers: [tasks[i : i + 3] for i in range(0, len(tasks), 3)],
    )
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        corpus = dataset.generate(
            dataset.load_spec(spec_file), tmp_path / "grouped", scheduler=cluster.scheduler_address
        )
    assert corpus.made == 4
    assert tree(tmp_path / "grouped") == tree(reference)


def test_task_groups_keep_the_order_and_balance_the_workers(spec_file):
    spec = dataset.parse_spec(
        {
            "seed": 1,
            "groups": [
                {
                    "name": "a",
                    "count": 100,
                    "template": {"case": 4, "bearing": "cavitated", "duration": 45.0},
                },
            ],
        }
    )
    tasks = spec.tasks()
    for workers in (1, 2, 8, 40):
        groups = dataset.task_groups(tasks, workers)
        assert [t for g in groups for t in g] == tasks  # every item once, in order
        # up to TASK_SIM_SECONDS of simulated time per task, at least four tasks per worker
        assert max(sum(t.duration for t in g) for g in groups) <= dataset.TASK_SIM_SECONDS
        assert len(groups) >= min(len(tasks), 4 * workers)
    assert len(dataset.task_groups(tasks, 1)) < len(tasks)  # items are grouped
    assert dataset.task_groups([], 2) == []


def test_draws_follow_the_spec_and_the_seed(spec_file):
    spec = dataset.load_spec(spec_file)
    a, b = spec.tasks(), spec.tasks(12)
    assert [t.id for t in a] == [
        "0000-blade_loss",
        "0001-blade_loss",
        "0002-healthy",
        "0003-dropout",
    ]
    for t in a[:2] + b[:2]:
        p = t.params
        assert 28.0 <= p["overrides.speed"] <= 34.0
        assert 1e-8 <= p["probe.noise_rms"] <= 1e-7
        assert 0.5 <= p["events.blade_loss.at"] <= 1.5
        assert 2e-5 <= p["events.blade_loss.set.unbalance"] <= 4e-5
        assert p["duration"] == 2.0
    assert a[2].params["overrides.speed"] in (30.0, 32.0)
    # another seed: other draws and other noise seeds; the same seed: the same ones
    assert a[0].params != b[0].params and a[1].params != b[1].params
    assert len({t.seed for t in a + b}) == 8
    assert [t.params for t in spec.tasks(11)] == [t.params for t in a]
    # item i depends on (spec, seed, i) only: a longer corpus has the same first items
    longer = dict(SPEC, groups=[dict(SPEC["groups"][0], count=5)] + SPEC["groups"][1:])
    more = dataset.parse_spec(json.loads(json.dumps(longer)), spec_file).tasks()
    assert [(t.params, t.seed) for t in more[:2]] == [(t.params, t.seed) for t in a[:2]]


def test_manifest_matches_the_bags_bytes(reference):
    doc = json.loads((reference / "manifest.json").read_text())
    assert doc["format"] == "rotor_sim-corpus/1"
    assert doc["complete"] is True and doc["seed"] == 11
    assert doc["spec"] == SPEC
    assert len(doc["items"]) == 4
    blocks = int(2.0 * BLOCKS_PER_S)
    for item in doc["items"]:
        bag = reference / item["bag"]
        assert sorted(p.name for p in bag.iterdir()) == sorted(
            ["metadata.yaml", f"{item['id']}_0.mcap"]
        )
        mcap_path = bag / f"{item['id']}_0.mcap"
        assert item["sha256"] == {
            mcap_path.name: hashlib.sha256(mcap_path.read_bytes()).hexdigest()
        }
        # count with the mcap library's own reader, independent of rotor_sim's
        counts: dict[str, int] = {}
        with open(mcap_path, "rb") as fh:
            for _, channel, _ in make_reader(fh).iter_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
        assert item["message_counts"] == counts
        assert item["labels"] == [
            {
                "start_s": i.start,
                "end_s": i.end,
                "label": i.label,
                "source": i.source,
                "name": i.name,
            }
            for i in read_labels(bag)
        ]
        assert counts["/probes/disc"] == counts["/shaft"] == counts["/clock"] == blocks
        assert counts["/truth"] == blocks
        assert item["duration_s"] == 2.0
    blade, healthy, drop = doc["items"][1], doc["items"][2], doc["items"][3]
    # the blade loss label starts at the drawn time, at the nearest RK4 step
    (ev,) = [x for x in blade["labels"] if x["source"] == "scenario"]
    assert ev["label"] == "unbalance" and ev["name"] == "blade_loss"
    assert abs(ev["start_s"] - blade["params"]["events.blade_loss.at"]) <= DT / 2 + 1e-12
    assert abs(ev["end_s"] - 2.0) <= 1.0 / BLOCKS_PER_S  # a step holds to the end of the run
    assert blade["message_counts"]["/truth/events"] == 1  # one edge: the start
    # a healthy item: regime labels only, no events topic messages
    assert healthy["labels"] and all(x["source"] == "model" for x in healthy["labels"])
    assert healthy["message_counts"].get("/truth/events", 0) == 0
    # a journal dropout over [0.5, 0.7) s loses the 4 blocks of the journal plane it covers
    assert drop["message_counts"]["/probes/journal"] == blocks - int(0.2 * BLOCKS_PER_S)
    assert drop["message_counts"]["/probes/disc"] == blocks
    # manifest.csv: the same records, nested fields as compact JSON
    rows = list(csv.DictReader(io.StringIO((reference / "manifest.csv").read_text())))
    assert [r["id"] for r in rows] == [i["id"] for i in doc["items"]]
    for r, item in zip(rows, doc["items"]):
        for key in ("params", "labels", "message_counts", "sha256"):
            assert json.loads(r[key]) == item[key]
        assert float(r["duration_s"]) == item["duration_s"] and int(r["seed"]) == item["seed"]


def test_resume_skips_finished_and_redoes_half_written(spec_file, reference, tmp_path):
    out = tmp_path / "resume"
    shutil.copytree(reference, out)
    items = out / "items"
    # an interrupted run: item 1 half-written in the staging area, item 2 never started
    partial = out / ".partial" / "0001-blade_loss"
    partial.parent.mkdir()
    shutil.move(items / "0001-blade_loss", partial)
    mcap = partial / "0001-blade_loss_0.mcap"
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    (partial / "metadata.yaml").unlink()
    shutil.rmtree(items / "0002-healthy")
    # and a finished item damaged on disk afterwards: its bytes no longer match the manifest
    damaged = items / "0003-dropout" / "0003-dropout_0.mcap"
    damaged.write_bytes(damaged.read_bytes()[:-100])
    kept = {
        p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in (items / "0000-blade_loss").iterdir()
    }
    corpus = dataset.generate(dataset.load_spec(spec_file), out, jobs=1)
    assert (corpus.made, corpus.skipped) == (3, 1)
    assert {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in kept} == kept
    assert tree(out) == tree(reference)


def test_interrupted_run_says_incomplete_then_resumes(spec_file, reference, tmp_path):
    out = tmp_path / "stopped"

    def stop_after_first(done, total, *_):
        if done == 1:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        dataset.generate(dataset.load_spec(spec_file), out, jobs=1, progress=stop_after_first)
    doc = json.loads((out / "manifest.json").read_text())
    assert doc["complete"] is False and [i["id"] for i in doc["items"]] == ["0000-blade_loss"]
    assert sorted(p.name for p in (out / "items").iterdir()) == ["0000-blade_loss"]
    assert not (out / ".partial").exists()
    dataset.generate(dataset.load_spec(spec_file), out, jobs=1)
    assert tree(out) == tree(reference)


def test_items_the_manifest_does_not_list_yet_are_kept(spec_file, reference, tmp_path):
    """The manifest is rewritten every MANIFEST_INTERVAL s, not per item: after a hard stop
    (no chance to rewrite it) finished items it does not list are described again from their
    bytes, not made again."""
    out = tmp_path / "killed"
    shutil.copytree(reference, out)
    doc = json.loads((out / "manifest.json").read_text())
    doc["items"] = doc["items"][:1]  # the last rewrite before the stop listed one item
    doc["complete"] = False
    (out / "manifest.json").write_text(json.dumps(doc, indent=1) + "\n")
    items = out / "items"
    kept = {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in items.rglob("*") if p.is_file()}
    corpus = dataset.generate(dataset.load_spec(spec_file), out, jobs=1)
    assert corpus.made == 0
    assert {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in kept} == kept
    assert tree(out) == tree(reference)


def _bad(group_changes: dict | None = None, **top) -> dict:
    spec = json.loads(json.dumps(SPEC))
    spec.update(top)
    if group_changes:
        spec["groups"][0].update(group_changes)
    return spec


BAD_SPECS = {
    "unknown template": (_bad({"template": "no_such_scenario"}), "no_such_scenario"),
    "bad distribution": (
        _bad({"draw": {"overrides.speed": {"uniform": [34.0, 28.0]}}}),
        "lo < hi",
    ),
    "unknown distribution": (
        _bad({"draw": {"overrides.speed": {"gauss": [30.0, 1.0]}}}),
        "distribution",
    ),
    "count zero": (_bad({"count": 0}), "count"),
    "count negative": (_bad({"count": -3}), "count"),
    "unknown event path": (_bad({"draw": {"events.nope.at": 1.0}}), "no event 'nope'"),
    "unknown parameter": (_bad({"draw": {"overrides.spede": 30.0}}), "spede"),
    "unknown path root": (_bad({"draw": {"physics.speed": 30.0}}), "unknown path"),
    "negative seed": (_bad(seed=-1), "seed"),
    "seed too large": (_bad(seed=2**63), "seed"),
    "seed not a number": (_bad(seed="abc"), "seed"),
    "draw outside the run": (
        _bad({"draw": {"duration": 2.0, "events.blade_loss.at": {"uniform": [3.0, 4.0]}}}),
        "groups[0] (blade_loss) item 0",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_SPECS))
def test_bad_spec_is_one_line_exit_2_nothing_written(case, tmp_path, capsys):
    spec, needle = BAD_SPECS[case]
    path = write_spec(tmp_path / "bad.yaml", spec)
    out = tmp_path / "corpus"
    assert main(["dataset", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("rotor_sim dataset: error:"), err
    assert needle in err, err
    assert not out.exists()


def test_bad_invocations(cli, spec_file, reference, tmp_path, capsys):
    res = cli("dataset", str(tmp_path / "missing.yaml"), "--out", str(tmp_path / "c"))
    assert res.returncode == 2 and res.stderr.strip().count("\n") == 0, res.stderr
    assert "missing.yaml" in res.stderr and not (tmp_path / "c").exists()
    # a corpus of another seed is never overwritten
    other = tmp_path / "other"
    shutil.copytree(reference, other)
    before = tree(other)
    assert main(["dataset", str(spec_file), "--out", str(other), "--seed", "12"]) == 2
    assert "another spec or seed" in capsys.readouterr().err
    assert tree(other) == before
    assert main(["dataset", str(spec_file), "--out", str(tmp_path / "d"), "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err and not (tmp_path / "d").exists()
    args = ["dataset", str(spec_file), "--out", str(tmp_path / "e"), "--jobs", "2"]
    assert main([*args, "--scheduler", "tcp://127.0.0.1:1"]) == 2
    assert "--scheduler" in capsys.readouterr().err and not (tmp_path / "e").exists()


def test_shipped_baseline_validates_and_covers_every_fault_kind():
    path = dataset.resolve_spec("baseline")
    assert path.name == "baseline.yaml"
    spec = dataset.load_spec(path)
    tasks = spec.tasks()
    labels: set[str] = set()
    healthy = 0
    for t in tasks:  # each t.scenario passed scenario.parse in load_spec
        events = t.scenario.get("events") or []
        labels |= {e.get("fault") or f"probe_{e['sensor']}" for e in events}
        healthy += not events
    wanted = set(scenario.FAULT_KINDS) | {f"probe_{s}" for s in scenario.SENSOR_FAULTS}
    assert wanted <= labels, wanted - labels
    assert healthy >= 20
    minutes = sum(t.duration for t in tasks) / 60
    assert 150 <= minutes <= 600, minutes  # "a few hundred simulated minutes"
    assert len({t.seed for t in tasks}) == len(tasks)
    assert os.path.basename(spec.raw["name"]) == "baseline"


def test_item_reaching_the_wall_stops_the_corpus_incomplete(tmp_path, capsys):
    # README (journal at the wall): Simulation 2 cavitated at the Table's 1e-3 s step reaches
    # the wall within 0.6 s; at 100 Hz (speed of case 2) it does so well inside a 2 s run.
    spec = {
        "seed": 1,
        "groups": [
            {
                "name": "whip",
                "count": 1,
                "template": {"case": 2, "bearing": "cavitated", "duration": 2.0},
            }
        ],
    }
    path = write_spec(tmp_path / "wall.yaml", spec)
    out = tmp_path / "corpus"
    assert main(["dataset", str(path), "--out", str(out), "--jobs", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "0000-whip" in err and "wall" in err, err
    doc = json.loads((out / "manifest.json").read_text())
    assert doc["complete"] is False and doc["items"] == []
    assert list((out / "items").iterdir()) == [] and not (out / ".partial").exists()


def test_a_corpus_of_another_version_is_refused(spec_file, reference, tmp_path):
    # items of two rotor_sim versions differ in their last bits: a corpus is finished by the
    # version that began it (the manifest names it), never mixed
    out = tmp_path / "old"
    shutil.copytree(reference, out)
    doc = json.loads((out / "manifest.json").read_text())
    assert doc["rotor_sim"] == rotor_sim.__version__
    for version in ("0.0.1", None):
        if version is None:
            del doc["rotor_sim"]  # a manifest from before versions were recorded
        else:
            doc["rotor_sim"] = version
        doc["complete"] = False
        (out / "manifest.json").write_text(json.dumps(doc, indent=1) + "\n")
        before = tree(out)
        with pytest.raises(dataset.DatasetError, match="begun by rotor_sim"):
            dataset.generate(dataset.load_spec(spec_file), out, jobs=1)
        assert tree(out) == before  # nothing written


def test_an_item_from_a_worker_of_another_version_stops_the_run(spec_file, tmp_path, monkeypatch):
    monkeypatch.setattr(dataset, "__version__", "9.9.9")  # this client; the worker is the real one
    with pytest.raises(dataset.DatasetError, match="install the same version on every worker"):
        dataset.generate(dataset.load_spec(spec_file), tmp_path / "mixed", jobs=1)
    doc = json.loads((tmp_path / "mixed" / "manifest.json").read_text())
    assert doc["items"] == [] and doc["complete"] is False
    assert not (tmp_path / "mixed" / ".partial").exists()
