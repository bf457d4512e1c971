"""``bag info`` notices what it cannot read; ``bag repair`` makes a bag whose index, statistics and
metadata.yaml match its contents -- from every damaged bag these tests can make.

Damage is made with byte surgery located by :mod:`mcap_bytes` (an independent reading of the MCAP
specification), and what *should* survive is counted by it too, never by rotor_sim's own reader.
"""

from __future__ import annotations

import json
import shutil
import struct

import lz4.frame
import numpy as np
import pytest
import zstandard

import mcap_bytes as mb
from conftest import run_cli
from rotor_sim import bag
from test_bag import write_bag


def one_file(d):
    (f,) = sorted(d.glob("*.mcap"))
    return f


def messages_before(path, cut: int) -> int:
    """Messages in the chunks that lie wholly before byte ``cut`` (what a reader can still trust)."""
    mf = mb.parse_file(path)
    return sum(len(c.messages) for c in mf.chunks if c.offset + c.length <= cut)


@pytest.fixture
def damaged(tmp_path):
    d = write_bag(tmp_path / "b", n=60, chunk_size=64 * 1024)
    return d, one_file(d)


def test_intact_bag_reports_ok(damaged):
    d, _ = damaged
    rep = bag.info(d)["integrity"]
    assert rep["ok"] and rep["problems"] == []
    assert run_cli("bag", "info", str(d)).returncode == 0


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_empty_last_chunk_is_reported_as_indexed_but_missing(tmp_path, compression):
    d = write_bag(tmp_path / "b", n=60, chunk_size=64 * 1024, compression=compression)
    p = one_file(d)
    last = mb.parse_file(p).chunks[-1]
    lost = last.index_message_count
    assert lost > 0
    empty = {"zstd": zstandard.compress(b""), "lz4": lz4.frame.compress(b""), "none": b""}[
        compression
    ]
    f = mb.chunk_fields(last)
    buf = bytearray(p.read_bytes())
    struct.pack_into("<QI", buf, f["usize"], 0, 0)
    struct.pack_into("<Q", buf, f["records_len"], len(empty))
    buf[f["records"] : f["records"] + len(empty)] = empty
    p.write_bytes(bytes(buf))
    info = bag.info(d)
    rep = info["integrity"]
    assert not rep["ok"]
    assert rep["files"][0]["indexed_but_missing"] == lost
    assert any("indexed but missing" in x for x in rep["problems"])
    assert any("metadata.yaml claims" in x for x in rep["problems"])
    r = run_cli("bag", "info", str(d))
    assert r.returncode == 1 and "damaged" in r.stderr and "Traceback" not in r.stderr
    fixed = tmp_path / "fixed"
    out = bag.repair(d, fixed)
    assert out["messages"] == 60 + 6 - lost
    assert mb.verify_bag(fixed) == []


def test_flipped_byte_fails_the_chunk_crc_and_is_skipped(tmp_path):
    d = write_bag(tmp_path / "b", n=60, chunk_size=64 * 1024, compression="none")
    p = one_file(d)
    chunks = mb.parse_file(p).chunks
    victim = chunks[1]
    buf = bytearray(p.read_bytes())
    buf[victim.records_offset + victim.compressed_size // 2] ^= 0x40
    p.write_bytes(bytes(buf))
    info = bag.info(d)
    rep = info["integrity"]
    assert not rep["ok"] and rep["files"][0]["damaged_chunks"]
    assert any("CRC" in x for x in rep["problems"])
    assert rep["files"][0]["indexed_but_missing"] == victim.index_message_count
    # the damaged chunk's blocks are missing (a gap), not read back as garbage stamps
    stream = info["probe_streams"]["/rig/probes/disc"]
    assert len(stream["gaps"]) == 1 and stream["duplicates"] == 0
    fixed = tmp_path / "fixed"
    bag.repair(d, fixed)
    assert mb.verify_bag(fixed) == []
    good = sum(len(c.messages) for c in chunks if c is not victim)
    assert sum(1 for _ in mb.messages(fixed)) == good


def test_no_metadata_yaml_and_no_footer(damaged, tmp_path):
    d, p = damaged
    (d / "metadata.yaml").unlink()
    mf = mb.parse_file(p)
    footer_at = next(r.offset for r in mf.records if r.opcode == mb.OP_FOOTER)
    p.write_bytes(p.read_bytes()[:footer_at])
    rep = bag.info(d)["integrity"]
    assert not rep["ok"] and not rep["files"][0]["complete"]
    assert any("no metadata.yaml" in x for x in rep["problems"])
    fixed = tmp_path / "fixed"
    bag.repair(d, fixed)
    assert mb.verify_bag(fixed) == []
    assert sum(1 for _ in mb.messages(fixed)) == 66


@pytest.mark.parametrize("compression", ["zstd", "none"])
def test_a_file_cut_at_any_byte(tmp_path, compression):
    d = write_bag(tmp_path / "b", n=40, chunk_size=32 * 1024, compression=compression)
    p = one_file(d)
    whole = p.read_bytes()
    rng = np.random.default_rng(7)
    cuts = sorted({0, 1, 7, 8, 9, 30, len(whole) - 1, *rng.integers(9, len(whole), 40).tolist()})
    for k, cut in enumerate(cuts):
        cd = tmp_path / f"cut{k}"
        cd.mkdir()
        (cd / p.name).write_bytes(whole[:cut])
        expect = messages_before(p, cut)
        if expect == 0:
            r = run_cli("bag", "repair", str(cd), "--out", str(tmp_path / f"fix{k}"))
            assert r.returncode != 0 and "Traceback" not in r.stderr, (cut, r.stderr)
            assert not (tmp_path / f"fix{k}").exists(), cut  # no empty "repaired" bag
            continue
        rep = bag.info(cd)["integrity"]
        assert not rep["ok"], cut
        fixed = tmp_path / f"fix{k}"
        out = bag.repair(cd, fixed)
        # the readable part: every message of every complete chunk before the cut (a chunk cut
        # in its middle is lost whole: its records are compressed together)
        assert out["messages"] == expect, (cut, out)
        assert mb.verify_bag(fixed) == [], cut
        shutil.rmtree(cd)
        shutil.rmtree(fixed)


def test_repair_keeps_messages_and_their_times(damaged, tmp_path):
    d, _ = damaged
    fixed = tmp_path / "fixed"
    bag.repair(d, fixed)
    orig = list(mb.messages(d))
    new = list(mb.messages(fixed))
    assert [(t, lt, data) for t, lt, data in new] == [(t, lt, data) for t, lt, data in orig]


def test_not_a_bag_is_refused_in_one_line(tmp_path):
    for name, content in [
        ("empty.mcap", b""),
        ("short.mcap", b"\x89MCAP0\r"),
        ("readme.mcap", b"# hello\n" * 20),
        ("random.mcap", bytes(np.random.default_rng(1).integers(0, 256, 100, dtype=np.uint8))),
    ]:
        f = tmp_path / name
        f.write_bytes(content)
        for args in (
            ("bag", "info", str(f)),
            ("bag", "repair", str(f), "--out", str(tmp_path / (name + ".fix"))),
        ):
            r = run_cli(*args)
            assert r.returncode == 2, (name, args, r.stdout, r.stderr)
            assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, (
                name,
                r.stderr,
            )
            assert not (tmp_path / (name + ".fix")).exists()


def test_info_output_is_json_even_for_a_damaged_bag(damaged):
    d, p = damaged
    p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    r = run_cli("bag", "info", str(d))
    assert r.returncode == 1
    assert json.loads(r.stdout)["integrity"]["ok"] is False
