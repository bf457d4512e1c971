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
from ..bag import BagError, BagReader, topics_of


class PlayerNode(RotorSimNode):
    """Replays a bag's messages on their recorded topics, with their QoS and timing."""

    NODE_NAME = "player"

    def __init__(self) -> None:
        super().__init__()
        self.params = rc.ParameterSet(self)
        self.params.declare(
            [
                rc.ParamDef("bag", "", "bag directory or .mcap file to play"),
                rc.ParamDef("rate", 1.0, "playback speed factor", constraints="> 0"),
                rc.ParamDef("loop", False, "start again at the end"),
                rc.ParamDef(
                    "start_offset",
                    0.0,
                    "skip this many seconds of the recording, s",
                    constraints=">= 0",
                ),
                rc.ParamDef("topics", [""], "topics to play; empty = all"),
                rc.ParamDef(
                    "clock",
                    False,
                    "publish /clock from the bag's log times (the recorded /clock is then not "
                    "replayed)",
                ),
                rc.ParamDef(
                    "clock_rate",
                    100.0,
                    "/clock publications per second of wall time, Hz",
                    constraints="> 0",
                ),
                rc.ParamDef(
                    "delay",
                    1.0,
                    "wait this long before playing so subscribers can match, s",
                    constraints=">= 0",
                ),
            ]
        )
        self.check_overrides()  # before any side effect (files, publishers)
        v = self.params.value
        self.path = v("bag")
        self.rate = v("rate")
        self.offset_ns = int(v("start_offset") * 1e9)
        if not self.path:
            raise StartupError("bag: required (-p bag:=PATH)")
        if not self.rate > 0 or v("start_offset") < 0 or v("delay") < 0 or not v("clock_rate") > 0:
            raise StartupError("rate and clock_rate must be > 0, start_offset and delay >= 0")
        try:
            topics = topics_of(self.path)
        except BagError as exc:
            raise StartupError(str(exc)) from None
        wanted = [t for t in v("topics") if t]
        self.clock = v("clock")
        if wanted:
            missing = [t for t in wanted if t not in topics]
            if missing:
                raise StartupError(f"topics: {missing} not in the bag; it has {sorted(topics)}")
            topics = {k: topics[k] for k in wanted}
        if self.clock:
            topics.pop("/clock", None)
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
        self.loop = v("loop")
        self.played = 0
        self._start_at = time.monotonic() + v("delay")
        self._restart()
        self.create_timer(0.002, self._tick)
        if self.pub_clock is not None:
            self.create_timer(1.0 / v("clock_rate"), self._publish_clock)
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
