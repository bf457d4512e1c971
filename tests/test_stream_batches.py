"""RigStream.next_blocks: the blocks of as many next_block calls, bit for bit.

The batch integrates many blocks in one call; everything a block carries -- samples, stamps,
truth, scenario edges and active events, the error of the last good block -- must be what the
one-block-at-a-time stream (the live node's path before it) gives.  Covered: a healthy stream
with probe noise, a drift (a parameter update every block), probe faults with dropouts, a crack
a speed ramp (never batched) and a run that ends at the bearing wall inside a batch.
"""

from __future__ import annotations

import dataclasses

import pytest

from rotor_sim.scenario import load, parse
from rotor_sim.simulator_config import SimulatorConfig, scenario_values


def config(sc) -> SimulatorConfig:
    return SimulatorConfig.from_flat(sc.case, sc.bearing, scenario_values(sc), None, sc)


def scenarios():
    noisy = {"name": "noisy", "case": 4, "bearing": "cavitated", "duration": 6.0}
    noisy["probe"] = {"noise_rms": 2.0e-7, "runout": 1.0e-6}
    yield "healthy_noisy", parse(noisy)
    for name in ("fouling", "probe_faults", "crack", "runup_case2"):
        sc = load(name)
        yield name, dataclasses.replace(sc, duration=min(sc.duration, 8.0))
    # case 2 with the pi-film bearing and the Table's p0 has no equilibrium: the journal reaches
    # the wall after about 0.6 s, inside a block
    yield "wall", parse({"name": "wall", "case": 2, "bearing": "cavitated", "duration": 3.0})


def fingerprint(block) -> tuple:
    truth = block.truth
    return (
        block.stamp_ns,
        block.end_ns,
        block.last_ns,
        block.samples,
        block.theta,
        block.omega,
        block.eccentricity,
        block.attitude,
        tuple((p, pb.stamp_ns, pb.points.tobytes()) for p, pb in block.planes.items()),
        None
        if truth is None
        else (
            truth.regime,
            truth.speed,
            truth.eccentricity,
            truth.attitude,
            truth.contact_force,
            truth.values.tobytes(),
        ),
        tuple((e.event.name, e.edge, e.time) for e in block.edges),
        tuple(e.name for e in block.active),
        None if block.error is None else str(block.error),
    )


def one_at_a_time(cfg) -> list[tuple]:
    s = cfg.make_stream()
    end = int(round(cfg.duration * 1e9))
    out = []
    while s.time_ns < end:
        b = s.next_block()
        if b is None:
            break
        out.append(fingerprint(b))
    return out


def batched(cfg, count: int) -> tuple[list[tuple], int]:
    s = cfg.make_stream()
    end = int(round(cfg.duration * 1e9))
    out, calls = [], 0
    while s.time_ns < end:
        blocks = s.next_blocks(count, end)
        calls += 1
        if not blocks:
            break
        out += [fingerprint(b) for b in blocks]
    return out, calls


@pytest.mark.parametrize(
    "name,sc", list(scenarios()), ids=lambda v: v if isinstance(v, str) else ""
)
def test_batches_are_the_single_blocks(name, sc):
    cfg = config(sc)
    want = one_at_a_time(cfg)
    assert want, "the stream gave no block"
    for count in (7, 20):
        got, calls = batched(cfg, count)
        assert len(got) == len(want)
        for i, (g, w) in enumerate(zip(got, want)):
            assert g == w, f"{name}: block {i} differs with batches of {count}"
        if name == "healthy_noisy":
            assert calls < len(want) / 3  # it did batch
    if name == "wall":
        assert want[-1][-1] is not None and "wall" in want[-1][-1]
        assert want[-1][3] < cfg.block_samples  # the last good block is short


@pytest.mark.parametrize(
    "name,sc", list(scenarios()), ids=lambda v: v if isinstance(v, str) else ""
)
def test_batch_messages_are_the_single_block_messages(name, sc):
    # the offline writer makes the messages of like blocks as array rows (rig_topics.
    # block_columns): each row must be block_messages' bytes for its block
    from rotor_sim import rig_topics

    cfg = config(sc)
    s = cfg.make_stream()
    end = int(round(cfg.duration * 1e9))
    runs = 0
    while s.time_ns < end:
        blocks = s.next_blocks(20, end)
        if not blocks:
            break
        assert [b for run in rig_topics.like_runs(blocks) for b in run] == blocks
        for run in rig_topics.like_runs(blocks):
            made = rig_topics.block_columns(s, run, align=4) if len(run) > 1 else None
            if made is not None:
                runs += 1
                keys, columns = made
                for k, b in enumerate(run):
                    want = rig_topics.block_messages(s, b, align=4)
                    assert [key for key, _ in want] == keys
                    assert [c[k].tobytes() for c in columns] == [data for _, data in want]
    if name in ("healthy_noisy", "fouling", "crack"):
        assert runs > 0  # the batch path was taken


@pytest.mark.parametrize(
    "name,sc", list(scenarios()), ids=lambda v: v if isinstance(v, str) else ""
)
def test_next_batch_columns_are_next_blocks(name, sc):
    # RigStream.next_batch gives a batch's leading like blocks as columns (no RigBlock each)
    # and rig_topics.batch_columns their messages: every value, every stream counter and every
    # message row must be next_blocks' and block_messages' for the same blocks
    from rotor_sim import rig_topics

    cfg = config(sc)
    a, b = cfg.make_stream(), cfg.make_stream()
    end = int(round(cfg.duration * 1e9))
    in_columns = 0
    while a.time_ns < end:
        want = a.next_blocks(20, end)
        cols, blocks = b.next_batch(20, end)
        state = (a.time_ns, a.samples_emitted, a.blocks_emitted, a.error is None)
        assert (b.time_ns, b.samples_emitted, b.blocks_emitted, b.error is None) == state
        if not want:
            assert cols is None and not blocks
            break
        k = 0 if cols is None else len(cols)
        assert [fingerprint(x) for x in blocks] == [fingerprint(x) for x in want[k:]]
        if cols is None:
            continue
        in_columns += k
        n = cols.samples
        for i, w in enumerate(want[:k]):
            assert not w.edges and w.error is None and w.samples == n
            assert [e.name for e in cols.active] == [e.name for e in w.active]
            assert (int(cols.stamp_ns[i]), int(cols.last_ns[i]), int(cols.end_ns[i])) == (
                w.stamp_ns,
                w.last_ns,
                w.end_ns,
            )
            assert (float(cols.theta[i]), float(cols.omega[i])) == (w.theta, w.omega)
            assert list(cols.points) == list(w.planes)
            for plane, pts in cols.points.items():
                assert w.planes[plane].stamp_ns == w.stamp_ns
                assert pts[i * n : (i + 1) * n].tobytes() == w.planes[plane].points.tobytes()
        rows = [
            [c[j].tobytes() for c in columns]
            for keys, columns, end_ns in rig_topics.batch_columns(b, cols, align=4)
            for j in range(len(end_ns))
        ]
        assert len(rows) == k
        for row, w in zip(rows, want[:k]):
            assert row == [data for _, data in rig_topics.block_messages(a, w, align=4)]
    if name in ("healthy_noisy", "fouling", "crack", "wall"):
        assert in_columns > 0  # the columns were taken


@pytest.mark.parametrize("name", ["blade_loss", "probe_faults", "rub"])
def test_offline_bag_is_the_same_without_the_batch_path(name, tmp_path, monkeypatch):
    # the whole bag through rig_bag's columns (array rows, McapWriter.add_columns) and through
    # the message-by-message path only: the same files, byte for byte
    from rotor_sim import rig_bag
    from rotor_sim.stream import RigStream

    sc = load(name)
    cfg = config(dataclasses.replace(sc, duration=min(sc.duration, 12.0)))
    columns, messages = tmp_path / "columns" / "bag", tmp_path / "messages" / "bag"
    rig_bag.write_bag(cfg, columns, compression="none", chunk_size=300_000)
    monkeypatch.setattr(RigStream, "next_batch", lambda s, *a: (None, s.next_blocks(*a)))
    rig_bag.write_bag(cfg, messages, compression="none", chunk_size=300_000)
    files = sorted(p.name for p in messages.iterdir())
    assert files == sorted(p.name for p in columns.iterdir()) and len(files) == 2
    for f in files:
        assert (columns / f).read_bytes() == (messages / f).read_bytes(), f


def test_wire_rows_is_wire_form_of_each_row():
    # rig_bag.wire_rows pads a batch's rows by hand (not np.pad): each row must be wire_form of
    # its bytes, every width modulo 4 included
    import numpy as np

    from rotor_sim.rig_bag import wire_form, wire_rows

    rng = np.random.default_rng(2)
    for width in (0, 1, 2, 3, 4, 5, 71, 72, 1581):
        rows = rng.integers(1, 256, (3, width), dtype=np.uint8)
        got = wire_rows(rows)
        assert got.dtype == np.uint8 and got.shape == (3, width + (-width % 4))
        assert [r.tobytes() for r in got] == [wire_form(r.tobytes()) for r in rows]
