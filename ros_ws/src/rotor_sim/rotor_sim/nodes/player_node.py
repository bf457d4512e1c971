"""``ros2 run rotor_sim player --ros-args -p bag:=PATH``: replay a bag without ``ros2 bag``.

Publishes the recorded (serialized) messages on their original topics with
their original QoS and timing, optionally faster or slower, looped, from an
offset, for a topic selection, and with a ``/clock`` driven by the bag.
"""

from __future__ import annotations

import time

from rosgraph_msgs.msg import Clock

from . import ros_common as rc
from .base import RotorSimNode, StartupError, run_node
from ..bag import BagError, BagReader
from ..errors import ParameterError
from ..player_config import PLAYER_DEFAULTS, PLAYER_SETTINGS, PlayerConfig


class PlayerNode(RotorSimNode):
    """Replays a bag's messages on their recorded topics, with their QoS and timing."""

    NODE_NAME = "player"

    def __init__(self) -> None:
        super().__init__()
        self.params = rc.ParameterSet(self)
        self.params.declare(
            [rc.ParamDef("bag", "", "bag directory or .mcap file to play")]
            + rc.defs_from_specs(PLAYER_SETTINGS, PLAYER_DEFAULTS)
            + [
                rc.ParamDef("loop", False, "start again at the end"),
                rc.ParamDef("topics", [""], "topics to play; empty = all"),
                rc.ParamDef(
                    "clock",
                    False,
                    "publish /clock from the bag's log times (instead of the recorded /clock)",
                ),
            ]
        )
        self.check_overrides()  # before any side effect (files, publishers)
        try:
            conf = PlayerConfig.from_flat({n: self.params.value(n) for n in self.params.defs})
        except (ParameterError, BagError) as exc:
            raise StartupError(str(exc)) from None
        self.path, self.rate, self.clock, self.loop = conf.bag, conf.rate, conf.clock, conf.loop
        self.offset_ns = int(conf.start_offset * 1e9)
        topics = conf.topics
        self.pubs = {}
        for name, info in topics.items():
            try:
                qos = rc.qos_from_dict(info.qos[0]) if info.qos else rc.STATE_QOS
                self.pubs[name] = self.create_publisher(rc.message_class(info.type), name, qos)
            except (ImportError, AttributeError, ValueError) as exc:
                self.get_logger().warning(f"not playing {name} ({info.type}): {exc}")
        self.pub_clock = (
            self.create_publisher(Clock, "/clock", rc.CLOCK_QOS) if self.clock else None
        )
        self.played = 0
        self._start_at = time.monotonic() + conf.delay
        self._restart()
        self.create_timer(0.002, self._tick)
        if self.pub_clock is not None:
            self.create_timer(1.0 / conf.clock_rate, self._publish_clock)
        self.get_logger().info(
            f"playing {self.path}: {len(self.pubs)} topics at rate {self.rate:g}"
        )

    def _restart(self) -> None:
        self._reader = BagReader(self.path)
        self._it = self._reader.messages(list(self.pubs))
        self._next = None
        self._t0_bag = None
        self._t0_wall = max(time.monotonic(), self._start_at)

    def _bag_now(self) -> int | None:
        if self._t0_bag is None:
            return None
        return self._t0_bag + int((time.monotonic() - self._t0_wall) * self.rate * 1e9)

    def _publish_clock(self) -> None:
        now = self._bag_now()
        if now is not None:
            self.pub_clock.publish(Clock(clock=rc.time_msg(now)))

    def _tick(self) -> None:
        if self.done.done() or time.monotonic() < self._start_at:
            return
        while True:
            if self._next is None:
                self._next = next(self._it, None)
                if self._next is None:
                    if self.loop:
                        self.get_logger().info(f"end of bag ({self.played} messages); looping")
                        self._restart()
                        return
                    self.get_logger().info(f"end of bag: {self.played} messages played")
                    problems = self._reader.integrity.all_problems()
                    if problems:
                        self.get_logger().warning(
                            f"the bag is damaged; played what is readable: {problems[0]}"
                            + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else "")
                        )
                    self.done.set_result(0)
                    return
                if self._t0_bag is None:
                    self._t0_bag = self._next.log_time + self.offset_ns
                if self._next.log_time < self._t0_bag:
                    self._next = None  # before the start offset
                    continue
            due = self._t0_wall + (self._next.log_time - self._t0_bag) / self.rate * 1e-9
            if due > time.monotonic():
                return
            pub = self.pubs.get(self._next.topic)
            if pub is not None:
                pub.publish(self._next.data)  # serialized CDR, as recorded
                self.played += 1
            self._next = None


def main(args=None, stop=None) -> None:
    """Run a :class:`PlayerNode` until the bag ends or a stop signal; exit with its code."""
    run_node(PlayerNode, args, stop)


if __name__ == "__main__":
    main()
