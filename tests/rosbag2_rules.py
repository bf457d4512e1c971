"""How rosbag2 (ROS 2 Jazzy) decodes bag metadata: a transcription of its C++ for tests.

Nothing here is rosbag2's own code: it is a Python re-statement of the decode rules, each
rule citing the C++ it comes from, so tests can check that a bag we write is one that
``ros2 bag info`` / ``ros2 bag play`` on Jazzy will accept, without a ROS 2 C++ install.

Sources read (line numbers drift; function names are given):

* ros2/rosbag2, branch ``jazzy`` (commit 64717ee802a29b15acdcecd36f3f8ef286ad18b8, 2024-10-16;
  identical in these files to ``rolling`` of the same day; metadata version 9 since #1476,
  release 0.25.0, so in every Jazzy release 0.26.x):

  - ``rosbag2_storage/include/rosbag2_storage/yaml.hpp`` -- ``convert<BagMetadata>::decode``,
    ``convert<TopicInformation>``, ``convert<TopicMetadata>``, ``convert<FileInformation>``,
    ``convert<std::chrono::nanoseconds>``, ``convert<time_point>``,
    ``convert<std::unordered_map<std::string, std::string>>``
  - ``rosbag2_storage/include/rosbag2_storage/qos.hpp`` -- ``decode_for_version``,
    ``Rosbag2QoS()`` (default depth), ``serialize_rclcpp_qos_vector(..., int version = 9)``
  - ``rosbag2_storage/src/rosbag2_storage/qos.cpp`` -- ``convert<rclcpp::QoS>::decode``,
    ``convert<rmw_time_t>::decode``, the policy ``decode``\\ s, ``to_rclcpp_qos_vector``,
    the ``*_FOXY_INFINITE`` constants
  - ``rosbag2_storage/src/rosbag2_storage/metadata_io.cpp`` -- ``MetadataIo::read_metadata``
    (``metadata.yaml`` root key), ``deserialize_metadata``
  - ``rosbag2_storage_mcap/src/mcap_storage.cpp`` -- ``MCAPStorage::read_metadata`` (the MCAP
    metadata record ``rosbag2`` and the channel metadata), ``create_topic``,
    ``update_metadata``, ``write_lock_free``

* ros2/rmw, branch ``jazzy`` (commit c90c29700291eb975688326a31f8915803cf277d):
  ``rmw/src/qos_string_conversions.c`` (``rmw_qos_*_policy_from_str``),
  ``rmw/include/rmw/types.h`` (enum values), ``rmw/include/rmw/time.h``
  (``RMW_DURATION_INFINITE``), ``rmw/src/time.c`` (``rmw_time_equal``, ``rmw_time_total_nsec``).

* jbeder/yaml-cpp tag ``0.8.0`` (what Jazzy builds against): ``include/yaml-cpp/node/impl.h``
  (``Node::as``, ``as_if<T, void>``, ``as_if<std::string, void>``, ``operator[] const``,
  ``IsDefined``, ``Type``), ``include/yaml-cpp/node/detail/impl.h`` (``node_data::get``),
  ``include/yaml-cpp/node/convert.h`` (``YAML_DEFINE_CONVERT_STREAMABLE``,
  ``convert<std::vector>``), ``src/convert.cpp`` (``convert<bool>::decode``),
  ``src/null.cpp`` (``IsNullString``), ``src/singledocparser.cpp`` (``HandleNode``: plain
  ``~``/``null``/``Null``/``NULL``/empty is a Null node), ``include/yaml-cpp/node/iterator.h``
  (``iterator_value``: a sequence element's ``first``/``second`` are zombie nodes).

yaml-cpp keeps every scalar as its source text (a quoted ``"5"`` converts to ``int`` as well as
a plain ``5``) and converts only when asked, so the YAML is parsed with PyYAML's *composer*
(``yaml.compose``, SafeLoader: nodes with the raw scalar text, no type guessing) rather than
``yaml.safe_load``; ``decode_*`` functions also accept objects already loaded with
``yaml.safe_load`` (they are dumped and composed again).  Every failure raises
:class:`Rosbag2DecodeError` naming the field and the yaml-cpp exception rosbag2 would see.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

__all__ = [
    "Rosbag2DecodeError",
    "decode_metadata_yaml",
    "decode_bag_metadata",
    "decode_serialized_metadata",
    "decode_qos_profiles",
    "decode_qos",
    "to_rclcpp_qos_vector",
    "read_mcap_metadata",
    "qos_warnings",
    "RMW_DURATION_INFINITE",
    "ENCODE_ORDER",
]


class Rosbag2DecodeError(ValueError):
    """rosbag2 would throw here.

    Attributes
    ----------
    field : str
        Dotted path of the YAML node (``rosbag2_bagfile_information.topics_with_message_count[0]...``).
    kind : str
        The yaml-cpp exception: ``InvalidNode`` (a missing key), ``BadConversion`` (wrong kind or
        unparsable scalar), ``BadSubscript`` (a key looked up in a scalar) or ``ParserException``.
    """

    def __init__(self, field: str, kind: str, message: str) -> None:
        self.field = field
        self.kind = kind
        super().__init__(f"{field or '<root>'}: {kind}: {message}")


# -- rmw constants ------------------------------------------------------------------------------
# rmw/include/rmw/time.h: #define RMW_DURATION_INFINITE {9223372036LL, 854775807LL}
RMW_DURATION_INFINITE = {"sec": 9223372036, "nsec": 854775807}
_INT64_MAX = 2**63 - 1
# rosbag2_storage/src/rosbag2_storage/qos.cpp (anonymous namespace): Foxy-era "infinities"
# translated to RMW_DURATION_INFINITE by convert<rmw_time_t>::decode
_FOXY_INFINITES = (
    (
        _INT64_MAX // 10**9,
        _INT64_MAX % 10**9,
    ),  # RMW_CYCLONEDDS_FOXY_INFINITE = rmw_time_from_nsec(INT64_MAX)
    (0x7FFFFFFF, 0xFFFFFFFF),  # RMW_FASTRTPS_FOXY_INFINITE
    (0x7FFFFFFF, 0x7FFFFFFF),  # RMW_CONNEXT_FOXY_INFINITE
)

# rmw/include/rmw/types.h enum values, and the names rmw/src/qos_string_conversions.c maps
# (rmw_qos_*_policy_from_str: strncmp with the literal's sizeof, i.e. exact, case-sensitive;
# anything else -> *_UNKNOWN, never an error)
_HISTORY = {"system_default": 0, "keep_last": 1, "keep_all": 2}  # UNKNOWN = 3
_RELIABILITY = {
    "system_default": 0,
    "reliable": 1,
    "best_effort": 2,
    "best_available": 4,
}  # UNKNOWN = 3
_DURABILITY = {
    "system_default": 0,
    "transient_local": 1,
    "volatile": 2,
    "best_available": 4,
}  # UNKNOWN = 3
_LIVELINESS = {
    "system_default": 0,
    "automatic": 1,
    "manual_by_topic": 3,
    "best_available": 5,
}  # UNKNOWN = 4
_HISTORY_UNKNOWN = (
    3  # RMW_QOS_POLICY_HISTORY_UNKNOWN (last enumerator of rmw_qos_history_policy_e)
)
# v8 (integer) form: names for the numbers, for the decoded result only
_N_HISTORY = {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"}
_N_RELIABILITY = {
    0: "system_default",
    1: "reliable",
    2: "best_effort",
    3: "unknown",
    4: "best_available",
}
_N_DURABILITY = {
    0: "system_default",
    1: "transient_local",
    2: "volatile",
    3: "unknown",
    4: "best_available",
}
_N_LIVELINESS = {
    0: "system_default",
    1: "automatic",
    2: "manual_by_node",
    3: "manual_by_topic",
    4: "unknown",
    5: "best_available",
}
# rosbag2_storage/include/rosbag2_storage/qos.hpp: Rosbag2QoS() : rclcpp::QoS(rmw_qos_profile_default.depth)
_RMW_QOS_PROFILE_DEFAULT_DEPTH = 10

# The order the encoders write keys in (yaml.hpp / qos.cpp ``encode``); rosbag2 looks keys up by
# name, so order is cosmetic, but it is what a Jazzy bag looks like.
ENCODE_ORDER = {
    "bag": [
        "version",
        "storage_identifier",
        "duration",
        "starting_time",
        "message_count",
        "topics_with_message_count",
        "compression_format",
        "compression_mode",
        "relative_file_paths",
        "files",
        "custom_data",
        "ros_distro",
    ],  # convert<BagMetadata>::encode
    "topic_information": ["topic_metadata", "message_count"],  # convert<TopicInformation>::encode
    "topic_metadata": [
        "name",
        "type",
        "serialization_format",
        "offered_qos_profiles",
        "type_description_hash",
    ],  # convert<TopicMetadata>::encode
    "file": [
        "path",
        "starting_time",
        "duration",
        "message_count",
    ],  # convert<FileInformation>::encode
    "qos": [
        "history",
        "depth",
        "reliability",
        "durability",
        "deadline",
        "lifespan",
        "liveliness",
        "liveliness_lease_duration",
        "avoid_ros_namespace_conventions",
    ],  # convert<rclcpp::QoS>::encode
    "rmw_time": ["sec", "nsec"],  # convert<rmw_time_t>::encode
}


# -- a yaml-cpp Node over PyYAML's composed nodes ---------------------------------------------------
_NULL_TAG = "tag:yaml.org,2002:null"
_NULL_STRINGS = ("", "~", "null", "Null", "NULL")  # yaml-cpp src/null.cpp IsNullString


class _Node:
    """The part of ``YAML::Node`` rosbag2 uses.  kind: map, seq, scalar, null or zombie (invalid)."""

    __slots__ = ("kind", "path", "raw")

    def __init__(self, kind: str, path: str, raw: Any = None) -> None:
        self.kind, self.path, self.raw = kind, path, raw

    @staticmethod
    def wrap(pnode: yaml.Node | None, path: str) -> "_Node":
        if pnode is None:  # empty document: YAML::Load("") is Node() -- type Null
            return _Node("null", path)
        if isinstance(pnode, yaml.MappingNode):
            return _Node("map", path, pnode.value)
        if isinstance(pnode, yaml.SequenceNode):
            return _Node("seq", path, pnode.value)
        # singledocparser.cpp HandleNode: a PLAIN scalar without an explicit tag whose text
        # IsNullString is a Null node; quoted "" or "null" stay scalars.
        if pnode.style is None and pnode.tag == _NULL_TAG and pnode.value in _NULL_STRINGS:
            return _Node("null", path)
        return _Node("scalar", path, pnode.value)

    # yaml-cpp impl.h ``const Node Node::operator[](const Key&) const`` + detail/impl.h ``node_data::get``
    def __getitem__(self, key: str) -> "_Node":
        path = f"{self.path}.{key}" if self.path else key
        if self.kind == "zombie":  # EnsureNodeExists(): !m_isValid -> throw InvalidNode
            raise Rosbag2DecodeError(
                self.path, "InvalidNode", f"'{key}' looked up in a missing node"
            )
        if self.kind == "scalar":  # node_data::get: case Scalar -> throw BadSubscript
            raise Rosbag2DecodeError(
                path, "BadSubscript", f"'{key}' looked up in the scalar {self.raw!r}"
            )
        if self.kind == "map":
            # find_if(m.first->equals(key)): a key matches when it is a scalar with that text; first match wins
            for k, v in self.raw:
                if (
                    isinstance(k, yaml.ScalarNode)
                    and _Node.wrap(k, "").kind == "scalar"
                    and k.value == key
                ):
                    return _Node.wrap(v, path)
        # Null / Undefined / Sequence (a string key is no index) / no such key -> ZombieNode
        return _Node("zombie", path)

    def items(self) -> list["_Node"]:
        return [_Node.wrap(v, f"{self.path}[{i}]") for i, v in enumerate(self.raw)]


def _load(text: str | bytes | Any, path: str = "") -> _Node:
    """``YAML::Load`` / ``YAML::LoadFile``: the first document of the text."""
    if not isinstance(text, (str, bytes)):
        text = yaml.safe_dump(
            text, sort_keys=False
        )  # objects from yaml.safe_load: back to YAML text
    try:
        docs = yaml.compose_all(text, Loader=yaml.SafeLoader)
        first = next(iter(docs), None)
    except yaml.YAMLError as exc:
        raise Rosbag2DecodeError(path, "ParserException", str(exc).replace("\n", " ")) from None
    return _Node.wrap(first, path)


def _missing(node: _Node, what: str) -> Rosbag2DecodeError:
    return Rosbag2DecodeError(
        node.path, "InvalidNode", f"required key missing (as<{what}>() on an invalid node)"
    )


def _bad(node: _Node, what: str, why: str = "") -> Rosbag2DecodeError:
    shown = {"scalar": repr(node.raw), "null": "null", "map": "a map", "seq": "a sequence"}.get(
        node.kind, node.kind
    )
    return Rosbag2DecodeError(node.path, "BadConversion", f"cannot convert {shown} to {what}{why}")


# -- yaml-cpp conversions ---------------------------------------------------------------------------
def _as_string(node: _Node) -> str:
    """``as<std::string>()`` -- impl.h ``as_if<std::string, void>``: Null -> "null", non-scalar throws."""
    if node.kind == "zombie":
        raise _missing(node, "std::string")
    if node.kind == "null":
        return "null"
    if node.kind != "scalar":
        raise _bad(node, "std::string")
    return node.raw


_INT_RE = re.compile(r"([+-]?)(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)[ \t\n\v\f\r]*\Z")


def _stream_int(text: str, lo: int, hi: int, unsigned: bool) -> int | None:
    """convert.h YAML_DEFINE_CONVERT_STREAMABLE::decode for an integer type.

    ``std::stringstream(input)``, ``unsetf(std::ios::dec)`` (so the base is detected like
    strtol base 0: ``0x`` hex, leading ``0`` octal), ``peek() == '-'`` refused for unsigned,
    ``stream >> std::noskipws >> rhs`` (no leading blanks) and ``(stream >> std::ws).eof()``
    (trailing blanks only).  Out of range -> failbit -> false.
    """
    if unsigned and text.startswith("-"):
        return None
    m = _INT_RE.match(text)
    if not m:
        return None
    sign, digits = m.groups()
    if digits[:2] in ("0x", "0X"):
        v = int(digits[2:], 16)
    elif digits.startswith("0"):
        v = int(digits, 8)
    else:
        v = int(digits)
    if sign == "-":
        v = -v
    return v if lo <= v <= hi else None


def _as_int(node: _Node, ctype: str) -> int:
    """``as<int>()`` / ``as<int32_t>()`` / ``as<uint32_t>()`` / ``as<uint64_t>()``."""
    lo, hi, unsigned = {
        "int": (-(2**31), 2**31 - 1, False),
        "uint32_t": (0, 2**32 - 1, True),
        "uint64_t": (0, 2**64 - 1, True),
    }[ctype]
    if node.kind == "zombie":
        raise _missing(node, ctype)
    if (
        node.kind != "scalar"
    ):  # decode: node.Type() != NodeType::Scalar -> false -> TypedBadConversion
        raise _bad(node, ctype)
    v = _stream_int(node.raw, lo, hi, unsigned)
    if v is None:
        raise _bad(node, ctype, " (not an integer in range, as an istream reads it)")
    return v


def _convert_int_decode(node: _Node) -> int | None:
    """``convert<int>::decode(node, out)`` called directly (no ``as``): false instead of a throw --
    but ``node.Type()`` still throws InvalidNode on a zombie (impl.h ``Node::Type``)."""
    if node.kind == "zombie":
        raise _missing(node, "int")
    if node.kind != "scalar":
        return None
    return _stream_int(node.raw, -(2**31), 2**31 - 1, False)


def _as_bool(node: _Node) -> bool:
    """``as<bool>()`` -- src/convert.cpp ``convert<bool>::decode``: y/yes/true/on and n/no/false/off,
    in lower case, UPPER case or Capitalized (IsFlexibleCase)."""
    if node.kind == "zombie":
        raise _missing(node, "bool")
    if node.kind != "scalar":
        raise _bad(node, "bool")
    s = node.raw
    flexible = (
        s == ""
        or s.islower()
        and s.isalpha()
        or (
            s[:1].isupper()
            and (s[1:] == "" or s[1:].isalpha() and (s[1:].islower() or s[1:].isupper()))
        )
    )
    if flexible:
        low = s.lower()
        for t, f in (("y", "n"), ("yes", "no"), ("true", "false"), ("on", "off")):
            if low == t:
                return True
            if low == f:
                return False
    raise _bad(node, "bool")


def _as_sequence(node: _Node, what: str) -> list[_Node]:
    """``as<std::vector<T>>()`` -- convert.h ``convert<std::vector<T>>::decode``: must be a sequence."""
    if node.kind == "zombie":
        raise _missing(node, what)
    if node.kind != "seq":
        raise _bad(node, what)
    return node.items()


def _decode_for_version_sequence(node: _Node, what: str) -> list[_Node]:
    """qos.hpp ``decode_for_version<T>``: ``!node.IsDefined()`` -> throw TypedBadConversion(node.Mark())
    (and ``Mark()`` of an invalid node itself throws InvalidNode); then the vector ``convert``\\ s of
    yaml.hpp / qos.cpp return false unless ``node.IsSequence()`` -> TypedBadConversion."""
    if node.kind == "zombie":
        raise _missing(node, what)
    if node.kind != "seq":
        raise _bad(node, what, " (a YAML sequence is required)")
    return node.items()


# -- rosbag2_storage/src/rosbag2_storage/qos.cpp --------------------------------------------------
def _decode_rmw_time(node: _Node) -> dict[str, int]:
    """``node[...].as<rmw_time_t>()`` -- qos.cpp ``convert<rmw_time_t>::decode``."""
    if node.kind == "zombie":  # Node::as: !m_isValid -> InvalidNode
        raise _missing(node, "rmw_time_t")
    sec = _as_int(node["sec"], "uint64_t")  # time.sec = node["sec"].as<uint64_t>()
    nsec = _as_int(node["nsec"], "uint64_t")  # time.nsec = node["nsec"].as<uint64_t>()
    # rmw_time_equal compares rmw_time_total_nsec (saturating at INT64_MAX), rmw/src/time.c
    total = _rmw_time_total_nsec(sec, nsec)
    if any(total == _rmw_time_total_nsec(s, n) for s, n in _FOXY_INFINITES):
        return dict(RMW_DURATION_INFINITE)  # time = RMW_DURATION_INFINITE
    return {"sec": sec, "nsec": nsec}


def _rmw_time_total_nsec(sec: int, nsec: int) -> int:
    """rmw/src/time.c ``rmw_time_total_nsec``."""
    if sec > _INT64_MAX // 10**9:
        return _INT64_MAX
    if nsec > _INT64_MAX - sec * 10**9:
        return _INT64_MAX
    return sec * 10**9 + nsec


def _policy_from_str(node: _Node, names: dict[str, int]) -> str:
    """qos.cpp ``convert<rmw_qos_*_policy_t>::decode``: ``rmw_qos_*_policy_from_str(node.as<std::string>())``.

    Reached through ``node.as<rmw_qos_*_policy_t>()``: a missing key is InvalidNode, a map or
    sequence is BadConversion (from ``as<std::string>``), a Null node is the string "null";
    every scalar is accepted and an unknown name decodes to ``unknown`` (no error)."""
    if node.kind == "zombie":
        raise _missing(node, "rmw_qos_policy_t")
    s = _as_string(node)
    return s if s in names else "unknown"


def decode_qos(qos_yaml: str | Any, path: str = "") -> dict[str, Any]:
    """One offered QoS profile: qos.cpp ``convert<rclcpp::QoS>::decode`` (through ``Rosbag2QoS``).

    Returns ``{history, depth, reliability, durability, deadline, lifespan, liveliness,
    liveliness_lease_duration, avoid_ros_namespace_conventions, format}`` with policies as
    rmw names (``unknown`` for a name rmw does not know) and ``format`` 8 or 9 (auto-detected).
    """
    return _decode_qos(_load(qos_yaml, path) if not isinstance(qos_yaml, _Node) else qos_yaml)


def _decode_qos(node: _Node) -> dict[str, Any]:
    # decode_for_version<Rosbag2QoS>(value, version): a sequence element is always defined.
    # "Try to auto-detect qos serialization format": the `version` argument is overwritten here,
    # so a v9 file with integer policies (or a v8 file with names) decodes all the same.
    history_int = _convert_int_decode(
        node["history"]
    )  # convert<int>::decode(node["history"], history_int)
    if history_int is not None and 0 <= history_int <= _HISTORY_UNKNOWN:
        # RMW_QOS_POLICY_HISTORY_SYSTEM_DEFAULT <= history_int <= RMW_QOS_POLICY_HISTORY_UNKNOWN -> version = 8
        fmt = 8
        history = _N_HISTORY[history_int]
        # reliability = static_cast<...>(node["reliability"].as<int>()) etc.: any int, no range check
        rel_i = _as_int(node["reliability"], "int")
        dur_i = _as_int(node["durability"], "int")
        liv_i = _as_int(node["liveliness"], "int")
        reliability = _N_RELIABILITY.get(rel_i, f"<{rel_i}>")
        durability = _N_DURABILITY.get(dur_i, f"<{dur_i}>")
        liveliness = _N_LIVELINESS.get(liv_i, f"<{liv_i}>")
    else:
        fmt = 9  # history = node["history"].as<rmw_qos_history_policy_t>(); version = 9
        history = _policy_from_str(node["history"], _HISTORY)
        reliability = _policy_from_str(node["reliability"], _RELIABILITY)
        durability = _policy_from_str(node["durability"], _DURABILITY)
        liveliness = _policy_from_str(node["liveliness"], _LIVELINESS)
    if history == "keep_last":
        depth = _as_int(node["depth"], "int")  # qos.keep_last(node["depth"].as<int>())
    else:
        # qos.history(history): depth is not read at all; it stays Rosbag2QoS()'s default
        depth = _RMW_QOS_PROFILE_DEFAULT_DEPTH
    return {
        "history": history,
        "depth": depth,
        "reliability": reliability,
        "durability": durability,
        # .deadline(node["deadline"].as<rmw_time_t>()) .lifespan(...) .liveliness(...)
        # .liveliness_lease_duration(...) .avoid_ros_namespace_conventions(node[...].as<bool>())
        "deadline": _decode_rmw_time(node["deadline"]),
        "lifespan": _decode_rmw_time(node["lifespan"]),
        "liveliness": liveliness,
        "liveliness_lease_duration": _decode_rmw_time(node["liveliness_lease_duration"]),
        "avoid_ros_namespace_conventions": _as_bool(node["avoid_ros_namespace_conventions"]),
        "format": fmt,
    }


def decode_qos_profiles(node_or_yaml: str | Any, path: str = "") -> list[dict[str, Any]]:
    """A YAML *sequence* of profiles: qos.cpp ``convert<std::vector<rclcpp::QoS>>::decode``
    (``if (!node.IsSequence()) return false;``) via ``decode_for_version``."""
    node = node_or_yaml if isinstance(node_or_yaml, _Node) else _load(node_or_yaml, path)
    return [
        _decode_qos(item)
        for item in _decode_for_version_sequence(node, "std::vector<rclcpp::QoS>")
    ]


def to_rclcpp_qos_vector(
    serialized: str, version: int = 9, path: str = "offered_qos_profiles"
) -> list[dict]:
    """qos.cpp ``to_rclcpp_qos_vector``: ``""`` -> ``[]``; else ``YAML::Load`` and decode a sequence.

    Used for the *string* forms: metadata version 4..8 ``offered_qos_profiles`` and the MCAP
    channel metadata ``offered_qos_profiles`` (any version).  ``version`` is passed on but the
    QoS decode auto-detects the format, so it has no effect."""
    if serialized == "":
        return []
    return decode_qos_profiles(_load(serialized, path))


def qos_warnings(profile: dict[str, Any]) -> list[str]:
    """Values rosbag2 *accepts* but cannot use to offer a publisher on playback (not decode errors).

    ``history: unknown`` is left out: rosbag2's own recorder writes it (the graph does not report
    history) and playback replaces history anyway (qos.cpp ``adapt_offer_to_recorded_offers``
    -> ``default_history()``)."""
    return [
        f"{k}: {profile[k]!r}"
        for k in ("reliability", "durability", "liveliness")
        if profile[k] == "unknown" or str(profile[k]).startswith("<")
    ]


# -- rosbag2_storage/include/rosbag2_storage/yaml.hpp ---------------------------------------------
def _as_nanoseconds(node: _Node) -> int:
    """``as<std::chrono::nanoseconds>()`` -- yaml.hpp ``convert<std::chrono::nanoseconds>::decode``:
    ``node["nanoseconds"].as<uint64_t>()``."""
    if node.kind == "zombie":
        raise _missing(node, "std::chrono::nanoseconds")
    return _as_int(node["nanoseconds"], "uint64_t")


def _as_time_point(node: _Node) -> int:
    """``as<time_point<high_resolution_clock>>()`` -- yaml.hpp ``convert<time_point>::decode``:
    ``node["nanoseconds_since_epoch"].as<uint64_t>()``."""
    if node.kind == "zombie":
        raise _missing(node, "std::chrono::time_point")
    return _as_int(node["nanoseconds_since_epoch"], "uint64_t")


def _as_string_map(node: _Node) -> dict[str, str]:
    """``as<std::unordered_map<std::string, std::string>>()`` -- yaml.hpp ``convert<unordered_map>::decode``.

    Iterates ``node.begin()..end()`` and ``emplace(it->first.as<std::string>(), it->second.as<std::string>())``:
    a map of scalars (or nulls -> "null") is fine, first of a duplicate key wins; ``~``, a scalar or
    an empty sequence iterate nothing; a non-empty sequence throws (its elements' ``first`` is a
    zombie node); a nested map/sequence value throws BadConversion."""
    if node.kind == "zombie":
        raise _missing(node, "std::unordered_map<std::string, std::string>")
    out: dict[str, str] = {}
    if node.kind == "map":
        for k, v in node.raw:
            key = _as_string(_Node.wrap(k, f"{node.path}.<key>"))
            val = _as_string(_Node.wrap(v, f"{node.path}.{key}"))
            out.setdefault(key, val)
    elif node.kind == "seq" and node.raw:
        raise Rosbag2DecodeError(
            f"{node.path}[0]", "InvalidNode", "a sequence element has no key (a map is required)"
        )
    return out


def _decode_topic_metadata(node: _Node, version: int) -> dict[str, Any]:
    """yaml.hpp ``convert<rosbag2_storage::TopicMetadata>::decode(node, topic, version)``."""
    out: dict[str, Any] = {
        "name": _as_string(node["name"]),  # node["name"].as<std::string>()
        "type": _as_string(node["type"]),  # node["type"].as<std::string>()
        "serialization_format": _as_string(node["serialization_format"]),  # .as<std::string>()
        "offered_qos_profiles": [],
    }
    if version >= 9:
        # decode_for_version<std::vector<rclcpp::QoS>>(node["offered_qos_profiles"], version): a SEQUENCE
        out["offered_qos_profiles"] = decode_qos_profiles(node["offered_qos_profiles"])
    elif version >= 4:
        # node["offered_qos_profiles"].as<std::string>() then to_rclcpp_qos_vector(qos_str, version): a STRING
        qos_node = node["offered_qos_profiles"]
        out["offered_qos_profiles"] = to_rclcpp_qos_vector(
            _as_string(qos_node), version, qos_node.path
        )
    if version >= 7:
        out["type_description_hash"] = _as_string(
            node["type_description_hash"]
        )  # .as<std::string>()
    else:
        out["type_description_hash"] = ""
    return out


def _decode_topic_information(node: _Node, version: int) -> dict[str, Any]:
    """yaml.hpp ``convert<rosbag2_storage::TopicInformation>::decode``."""
    tm = node["topic_metadata"]
    if tm.kind == "zombie":  # decode_for_version: !IsDefined()
        raise _missing(tm, "rosbag2_storage::TopicMetadata")
    return {
        "topic_metadata": _decode_topic_metadata(tm, version),
        "message_count": _as_int(
            node["message_count"], "uint64_t"
        ),  # node["message_count"].as<uint64_t>()
    }


def _decode_file_information(node: _Node) -> dict[str, Any]:
    """yaml.hpp ``convert<rosbag2_storage::FileInformation>::decode`` (through ``element.as<T>()``)."""
    return {
        "path": _as_string(node["path"]),
        "starting_time": _as_time_point(node["starting_time"]),
        "duration": _as_nanoseconds(node["duration"]),
        "message_count": _as_int(node["message_count"], "uint64_t"),
    }


def _decode_bag_metadata(node: _Node) -> dict[str, Any]:
    """yaml.hpp ``convert<rosbag2_storage::BagMetadata>::decode`` -- every field, gated by version."""
    if node.kind == "zombie":
        raise _missing(node, "rosbag2_storage::BagMetadata")
    version = _as_int(node["version"], "int")  # node["version"].as<int>()
    out: dict[str, Any] = {
        "version": version,
        "storage_identifier": _as_string(node["storage_identifier"]),  # .as<std::string>()
        "duration": _as_nanoseconds(node["duration"]),  # .as<std::chrono::nanoseconds>()
        "starting_time": _as_time_point(node["starting_time"]),  # .as<time_point<...>>()
        "message_count": _as_int(node["message_count"], "uint64_t"),  # .as<uint64_t>()
    }
    # decode_for_version<std::vector<TopicInformation>>(node["topics_with_message_count"], metadata.version)
    out["topics_with_message_count"] = [
        _decode_topic_information(t, version)
        for t in _decode_for_version_sequence(
            node["topics_with_message_count"], "std::vector<rosbag2_storage::TopicInformation>"
        )
    ]
    # node["relative_file_paths"].as<std::vector<std::string>>()
    out["relative_file_paths"] = [
        _as_string(p)
        for p in _as_sequence(node["relative_file_paths"], "std::vector<std::string>")
    ]
    out["compression_format"] = out["compression_mode"] = ""
    if version >= 3:  # "fields introduced by rosbag2_compression"
        out["compression_format"] = _as_string(node["compression_format"])
        out["compression_mode"] = _as_string(node["compression_mode"])
    out["files"] = []
    if version >= 5:  # node["files"].as<std::vector<rosbag2_storage::FileInformation>>()
        out["files"] = [
            _decode_file_information(f)
            for f in _as_sequence(node["files"], "std::vector<rosbag2_storage::FileInformation>")
        ]
    out["custom_data"] = {}
    if version >= 6:  # node["custom_data"].as<std::unordered_map<std::string, std::string>>()
        out["custom_data"] = _as_string_map(node["custom_data"])
    out["ros_distro"] = ""
    if version >= 8:  # node["ros_distro"].as<std::string>()
        out["ros_distro"] = _as_string(node["ros_distro"])
    return out


def decode_metadata_yaml(text: str | Any) -> dict[str, Any]:
    """A bag's ``metadata.yaml``: metadata_io.cpp ``MetadataIo::read_metadata`` --
    ``YAML::LoadFile(...)["rosbag2_bagfile_information"].as<rosbag2_storage::BagMetadata>()``."""
    root = _load(text)
    return _decode_bag_metadata(root["rosbag2_bagfile_information"])


decode_bag_metadata = decode_metadata_yaml  # the name the brief asked for


def decode_serialized_metadata(text: str | Any) -> dict[str, Any]:
    """``serialized_metadata`` of the MCAP metadata record ``rosbag2``: mcap_storage.cpp
    ``MCAPStorage::read_metadata`` -- ``YAML::Load(serialized_metadata)`` then
    ``YAML::convert<rosbag2_storage::BagMetadata>::decode(metadata_node, metadata_)``: the BagMetadata
    map itself at the root (no ``rosbag2_bagfile_information`` key), same rules as metadata.yaml."""
    return _decode_bag_metadata(_load(text, "serialized_metadata"))


# -- rosbag2_storage_mcap/src/mcap_storage.cpp MCAPStorage::read_metadata ------------------------
def read_mcap_metadata(path: str) -> dict[str, Any]:
    """What the Jazzy MCAP plugin reads from one ``.mcap`` file (``ros2 bag info x.mcap``, and every
    ``storage_->get_metadata()`` of a reader, e.g. ``SequentialReader::seek`` during play).

    * every Metadata record named ``rosbag2`` (summary metadata index order; a later one overwrites):
      if its ``serialized_metadata`` is non-empty it is decoded as :func:`decode_serialized_metadata`,
      else ``metadata_.version = 8``; an optional ``ROS_DISTRO`` key overrides ``ros_distro``
      (other keys are ignored);
    * then message_count / duration / starting_time come from the Statistics record, and
      topics_with_message_count is rebuilt from the channels: name = channel.topic,
      serialization_format = channel.messageEncoding, type = schema.name,
      ``offered_qos_profiles`` = ``to_rclcpp_qos_vector(channel.metadata["offered_qos_profiles"],
      metadata_.version)`` when present, ``type_description_hash`` = channel.metadata
      ``topic_type_hash`` when present; count from the statistics' channelMessageCounts.
    """
    from mcap.reader import make_reader

    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        if summary is None or summary.statistics is None:
            raise Rosbag2DecodeError(
                str(path),
                "McapError",
                "no summary/statistics (mcap_reader_->statistics().value())",
            )
        meta: dict[str, Any] = {"version": 9, "ros_distro": ""}
        records = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        for m in records:
            sm = m.metadata.get("serialized_metadata", "")
            if sm:
                meta = decode_serialized_metadata(sm)
            else:
                meta["version"] = 8
            if "ROS_DISTRO" in m.metadata:
                meta["ros_distro"] = m.metadata["ROS_DISTRO"]
        stats = summary.statistics
        meta["message_count"] = stats.message_count
        meta["duration"] = stats.message_end_time - stats.message_start_time
        meta["starting_time"] = stats.message_start_time
        meta["storage_identifier"] = "mcap"
        meta["relative_file_paths"] = [str(path)]
        topics = []
        for cid, ch in summary.channels.items():
            schema = summary.schemas.get(ch.schema_id)
            if schema is None:
                raise Rosbag2DecodeError(
                    ch.topic, "runtime_error", "Could not find schema for topic"
                )
            tm = {
                "name": ch.topic,
                "type": schema.name,
                "serialization_format": ch.message_encoding,
                "offered_qos_profiles": [],
                "type_description_hash": "",
            }
            if "offered_qos_profiles" in ch.metadata:
                tm["offered_qos_profiles"] = to_rclcpp_qos_vector(
                    ch.metadata["offered_qos_profiles"],
                    meta["version"],
                    f"channel[{ch.topic}].offered_qos_profiles",
                )
            if "topic_type_hash" in ch.metadata:
                tm["type_description_hash"] = ch.metadata["topic_type_hash"]
            topics.append(
                {"topic_metadata": tm, "message_count": stats.channel_message_counts.get(cid, 0)}
            )
        meta["topics_with_message_count"] = topics
        meta["rosbag2_records"] = len(records)
        return meta
