"""The player node's configuration: one spec table, one validated object (no rclpy).

:meth:`PlayerConfig.from_flat` checks the settings against :data:`PLAYER_SETTINGS`
and chooses the topics to play from the bag's own topic list.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from .bag_reader import TopicInfo, topics_of
from .errors import ParameterError
from .params import ParamSpec, check_value, spec

#: Numeric settings of the player node: unit, meaning, range.
PLAYER_SETTINGS: dict[str, ParamSpec] = {
    "rate": spec("1", "playback speed factor", 0.0, 1000.0, lo_open=True),
    "start_offset": spec("s", "skip this much of the recording", 0.0, 1e7),
    "clock_rate": spec(
        "Hz", "/clock publications per second of wall time (with clock)", 0.0, 1000.0, lo_open=True
    ),
    "delay": spec("s", "wait this long before playing so subscribers can match", 0.0, 3600.0),
}
PLAYER_DEFAULTS: dict[str, float] = {
    "rate": 1.0,
    "start_offset": 0.0,
    "clock_rate": 100.0,
    "delay": 1.0,
}


@dataclass(frozen=True)
class PlayerConfig:
    """What to play and how.

    Attributes
    ----------
    bag : str
        Bag directory or ``.mcap`` file.
    topics : dict of str to TopicInfo
        The topics to publish (the bag's, or the chosen ones; without ``/clock`` when the
        player makes its own).
    rate, start_offset, clock_rate, delay : float
        Speed factor (1), skipped recording (s), /clock rate (Hz), wait before playing (s).
    loop, clock : bool
    """

    bag: str
    topics: dict[str, TopicInfo]
    rate: float
    start_offset: float
    clock_rate: float
    delay: float
    loop: bool
    clock: bool

    @classmethod
    def from_flat(cls, values: Mapping[str, Any]) -> "PlayerConfig":
        """Build from the node's flat values; reads the bag's topic list (raises BagError).

        Raises
        ------
        ParameterError
            Naming the offending setting.
        """
        num = {
            n: check_value(n, values.get(n, PLAYER_DEFAULTS[n]), PLAYER_SETTINGS)
            for n in PLAYER_SETTINGS
        }
        path = str(values.get("bag") or "")
        if not path:
            raise ParameterError("bag", "required (-p bag:=PATH)")
        topics = topics_of(path)
        wanted = [t for t in values.get("topics") or [] if t]
        if wanted:
            missing = [t for t in wanted if t not in topics]
            if missing:
                have = sorted(topics)
                listed = ", ".join(have[:8]) + (
                    f" and {len(have) - 8} more" if len(have) > 8 else ""
                )
                raise ParameterError("topics", f"{missing} not in the bag; it has {listed}")
            topics = {k: topics[k] for k in wanted}
        clock = bool(values.get("clock", False))
        if clock:
            topics.pop("/clock", None)  # the player's own /clock replaces the recorded one
        return cls(
            path,
            topics,
            num["rate"],
            num["start_offset"],
            num["clock_rate"],
            num["delay"],
            bool(values.get("loop", False)),
            clock,
        )
