"""One malformed probe block in a bag is reported and skipped, never a reason to refuse the bag."""

from __future__ import annotations

import json

import numpy as np
from rclpy.serialization import serialize_message

from rotor_sim import bag
from rotor_sim.blocks import ProbeBlock
from rotor_sim.nodes import ros_common as rc

N = 500
PERIOD = 1e-4


def block(k: int):
    t = np.arange(N) * PERIOD
    ta = k * N * PERIOD + t
    b = ProbeBlock(
        int(round(k * N * PERIOD * 1e9)),
        t,
        1e-5 * np.sin(2 * np.pi * 100 * ta),
        1e-5 * np.cos(2 * np.pi * 100 * ta),
        np.mod(2 * np.pi * 100 * ta, 2 * np.pi),
    )
    return rc.block_msg(b, "rotor_sim/disc_probes")


def test_a_malformed_block_is_listed_and_the_rest_is_read(tmp_path, cli):
    d = tmp_path / "b"
    with bag.BagWriter(d) as w:
        w.add_topic(
            bag.TopicInfo("/rig/probes/disc", "sensor_msgs/msg/PointCloud2", (bag.qos_dict(),))
        )
        for k in range(60):
            m = block(k)
            if k == 30:
                m.point_step = 0  # a layout no reader can use
            w.write("/rig/probes/disc", serialize_message(m), 1_000_000_000 + k * 50_000_000)
    info = bag.info(d)
    s = info["probe_streams"]["/rig/probes/disc"]
    assert len(s["malformed_blocks"]) == 1 and "point_step 0" in s["malformed_blocks"][0]
    # the bag itself is intact; the stream has the one block's gap, and every other block
    assert info["integrity"]["ok"] and s["samples"] == 59 * N and len(s["gaps"]) == 1
    r = cli("bag", "info", str(d))
    assert r.returncode == 0 and "Traceback" not in r.stderr
    r = cli("analyze", str(d), "--summary")
    assert r.returncode == 0, r.stderr
    assert "point_step 0" in r.stderr  # said once, as a warning
    rep = json.loads(r.stdout)
    assert rep["planes"]["disc"]["final_state"] is not None
