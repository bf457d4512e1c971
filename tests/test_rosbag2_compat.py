"""Bags we write against what rosbag2 (Jazzy) requires and writes.

``rosbag2_rules`` transcribes rosbag2's C++ decode (yaml.hpp / qos.cpp / mcap_storage.cpp, each
rule cited there).  The reference of what rosbag2 itself writes is an excerpt, quoted below
(:data:`REAL_V9_EXCERPT`, :data:`REAL_V8_FACTS`), of bags in rosbag2's own test resources; the
files themselves are not copied into this repository.  Three groups:

* the transcription accepts real rosbag2 bags and rejects what rosbag2 rejects;
* a bag from :class:`rotor_sim.bag.BagWriter` decodes (metadata.yaml, the MCAP ``rosbag2``
  record, the channel metadata) as rosbag2 would decode it;
* its YAML has the same keys and value types as rosbag2's own output.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

import rosbag2_rules as R
from rosbag2_rules import Rosbag2DecodeError

#: Excerpt, byte for byte except that 16 of its 17 topics are left out, of the only version-9
#: metadata.yaml that rosbag2 itself wrote in its repository: ros2/rosbag2 commit 92b5beb77 (rolling;
#: the encoder, yaml.hpp and qos.cpp, is the same on jazzy 64717ee8), path
#: rosbag2_tests/resources/mcap/bag_with_topics_and_service_events_and_action/metadata.yaml.
#: (Upstream's relative_file_paths entry ends in a trailing space; kept.)
REAL_V9_EXCERPT = """\
rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 47335781959
  starting_time:
    nanoseconds_since_epoch: 1741940193171291565
  message_count: 34
  topics_with_message_count:
    - topic_metadata:
        name: /test_topic2
        type: std_msgs/msg/String
        serialization_format: cdr
        offered_qos_profiles:
          - history: unknown
            depth: 0
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
      message_count: 34
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - bag_with_topics_and_service_events_and_action.mcap\x20
  files:
    - path: bag_with_topics_and_service_events_and_action.mcap
      starting_time:
        nanoseconds_since_epoch: 1741940193171291565
      duration:
        nanoseconds: 47335781959
      message_count: 34
  custom_data: ~
  ros_distro: rolling
"""
#: What the MCAP file of a bag rosbag2 Jazzy wrote holds, read off ros2/rosbag2 branch jazzy
#: (commit 64717ee8), rosbag2_tests/resources/mcap/bag_with_topics_and_service_events/
#: bag_with_topics_and_service_events.mcap (metadata version 8, before policy names): header
#: profile, the metadata records (one at open, one at close) and their keys, and the first
#: channel's metadata, quoted.
REAL_V8_FACTS = {
    "profile": "ros2",
    "records": [("rosbag2", ["serialized_metadata"]), ("rosbag2", ["serialized_metadata"])],
    "channel_metadata": {
        "offered_qos_profiles": "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n"
        "    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n"
        "    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n"
        "    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false",
        "topic_type_hash": "RIHS01_eee55533636293ac7c94c62432eedb5777eb849847d2a17b4dcead8c4a20ab32",
    },
}

QOS_PATH = (
    "rosbag2_bagfile_information.topics_with_message_count[0].topic_metadata.offered_qos_profiles"
)


# -- helpers ---------------------------------------------------------------------------------------
def mcap_parts(path: Path):
    """(header, summary, [Metadata records]) of one MCAP file."""
    with open(path, "rb") as fh:
        r = make_reader(fh)
        return r.get_header(), r.get_summary(), list(r.iter_metadata())


def real_v9() -> dict:
    return yaml.safe_load(REAL_V9_EXCERPT)


def real_qos_entry() -> dict:
    """The first offered QoS profile of the real v9 metadata.yaml (as yaml.safe_load reads it)."""
    return real_v9()["rosbag2_bagfile_information"]["topics_with_message_count"][0][
        "topic_metadata"
    ]["offered_qos_profiles"][0]


def shape_diffs(ours, ref, path: str = "") -> list[str]:
    """Where ``ours`` differs from ``ref`` in keys (and their order) or value types.

    Every element of a list of ours is compared with the first element of the reference list.
    ``custom_data``: rosbag2 writes ``~`` when empty, else a map of strings -- both accepted.
    """
    if path.endswith("custom_data"):
        ok = ours is None or (
            isinstance(ours, dict)
            and all(isinstance(k, str) and isinstance(v, str) for k, v in ours.items())
        )
        return [] if ok else [f"{path}: {ours!r} is neither ~ nor a map of strings"]
    if isinstance(ref, dict):
        if not isinstance(ours, dict):
            return [f"{path}: {type(ours).__name__} where rosbag2 writes a map"]
        out = []
        if list(ours) != list(ref):
            out.append(f"{path}: keys {list(ours)} != rosbag2's {list(ref)}")
        for k in ref:
            if k in ours:
                out += shape_diffs(ours[k], ref[k], f"{path}.{k}" if path else k)
        return out
    if isinstance(ref, list):
        if not isinstance(ours, list):
            return [f"{path}: {type(ours).__name__} where rosbag2 writes a sequence"]
        out = []
        for i, item in enumerate(ours):
            if ref:
                out += shape_diffs(item, ref[0], f"{path}[{i}]")
        return out
    if type(ours) is not type(ref):
        return [
            f"{path}: {type(ours).__name__} {ours!r} where rosbag2 writes {type(ref).__name__} {ref!r}"
        ]
    return []


@pytest.fixture(scope="module")
def our_bag(tmp_path_factory):
    """A bag from our writer: one /x std_msgs/msg/String topic, three messages."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from rotor_sim.bag import BagWriter, TopicInfo, qos_dict

    d = tmp_path_factory.mktemp("compat") / "b"
    with BagWriter(d, "zstd") as w:
        w.add_topic(TopicInfo("/x", "std_msgs/msg/String", (qos_dict(),)))
        for k in range(3):
            w.write(
                "/x",
                serialize_message(String(data=f"hi {k}")),
                1_700_000_000_000_000_000 + k * 10_000_000,
            )
    return d


def our_mcap(d: Path) -> Path:
    files = sorted(d.glob("*.mcap"))
    assert files == [d / "b_0.mcap"], files
    return files[0]


def our_records(d: Path):
    return [m for m in mcap_parts(our_mcap(d))[2] if m.name == "rosbag2"]


# == 1. the transcription against real rosbag2 bags ====================================================
def test_real_v9_metadata_yaml_decodes():
    m = R.decode_metadata_yaml(REAL_V9_EXCERPT)
    assert m["version"] == 9 and m["storage_identifier"] == "mcap"
    assert m["message_count"] == 34 and len(m["topics_with_message_count"]) == 1
    assert m["relative_file_paths"] == ["bag_with_topics_and_service_events_and_action.mcap"]
    assert m["custom_data"] == {} and m["ros_distro"] == "rolling"
    for t in m["topics_with_message_count"]:
        assert t["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
        for q in t["topic_metadata"]["offered_qos_profiles"]:
            assert q["format"] == 9 and R.qos_warnings(q) == []
            # what `ros2 bag record` writes: history not known from the graph, depth not read then
            assert q["history"] == "unknown" and q["depth"] == 10
            assert q["deadline"] == R.RMW_DURATION_INFINITE


def test_real_v8_channel_metadata_decodes():
    """The channel string of a real rosbag2 Jazzy bag (integer policies, version <= 8 form)."""
    (q,) = R.to_rclcpp_qos_vector(REAL_V8_FACTS["channel_metadata"]["offered_qos_profiles"])
    assert q["format"] == 8 and not R.qos_warnings(q)
    assert (q["reliability"], q["durability"]) == ("reliable", "volatile")


def _qos_as_string(meta_text: str) -> str:
    """The real v9 metadata.yaml with every offered_qos_profiles turned into a quoted YAML string
    (the version <= 8 form) -- what our writer currently does."""
    doc = yaml.safe_load(meta_text)
    for t in doc["rosbag2_bagfile_information"]["topics_with_message_count"]:
        tm = t["topic_metadata"]
        tm["offered_qos_profiles"] = yaml.safe_dump(
            tm["offered_qos_profiles"], sort_keys=False
        ).strip()
    return yaml.safe_dump(doc, sort_keys=False)


def test_rejects_v9_with_qos_as_string():
    with pytest.raises(Rosbag2DecodeError) as exc:
        R.decode_metadata_yaml(_qos_as_string(REAL_V9_EXCERPT))
    assert exc.value.kind == "BadConversion"
    assert exc.value.field == QOS_PATH
    # ... and the same text with version 8 is fine: the string form belongs to versions 4..8
    R.decode_metadata_yaml(_qos_as_string(REAL_V9_EXCERPT).replace("version: 9", "version: 8", 1))


# -- the transcription's strictness, on a minimal document -----------------------------------------
MINIMAL_V9 = """\
rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 5
  starting_time:
    nanoseconds_since_epoch: 7
  message_count: 1
  topics_with_message_count:
    - topic_metadata:
        name: /x
        type: std_msgs/msg/String
        serialization_format: cdr
        offered_qos_profiles:
          - history: keep_last
            depth: 10
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_x
      message_count: 1
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - b_0.mcap
  files:
    - path: b_0.mcap
      starting_time:
        nanoseconds_since_epoch: 7
      duration:
        nanoseconds: 5
      message_count: 1
  custom_data: ~
  ros_distro: jazzy
"""


def _edit(old: str, new: str, text: str = MINIMAL_V9) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def test_minimal_v9_decodes():
    m = R.decode_metadata_yaml(MINIMAL_V9)
    q = m["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"][0]
    assert q["history"] == "keep_last" and q["depth"] == 10 and q["format"] == 9
    assert m["files"][0]["duration"] == 5 and m["custom_data"] == {} and m["ros_distro"] == "jazzy"


@pytest.mark.parametrize(
    "old,new,field,kind",
    [
        ("  ros_distro: jazzy\n", "", "rosbag2_bagfile_information.ros_distro", "InvalidNode"),
        ("  custom_data: ~\n", "", "rosbag2_bagfile_information.custom_data", "InvalidNode"),
        (
            "    nanoseconds: 5\n",
            "    nanoseconds: -5\n",
            "rosbag2_bagfile_information.duration.nanoseconds",
            "BadConversion",
        ),
        (
            "  message_count: 1\n",
            "  message_count: 1.0\n",
            "rosbag2_bagfile_information.message_count",
            "BadConversion",
        ),
        (
            "  version: 9\n",
            "  version: nine\n",
            "rosbag2_bagfile_information.version",
            "BadConversion",
        ),
        (
            "        type_description_hash: RIHS01_x\n",
            "",
            QOS_PATH.replace("offered_qos_profiles", "type_description_hash"),
            "InvalidNode",
        ),
        (
            "        name: /x\n",
            "        name: [/x]\n",
            QOS_PATH.replace("offered_qos_profiles", "name"),
            "BadConversion",
        ),
        ("            depth: 10\n", "", QOS_PATH + "[0].depth", "InvalidNode"),
        (
            "            avoid_ros_namespace_conventions: false\n",
            "            avoid_ros_namespace_conventions: 0\n",
            QOS_PATH + "[0].avoid_ros_namespace_conventions",
            "BadConversion",
        ),
        (
            "              sec: 9223372036\n",
            "              sec: -1\n",
            QOS_PATH + "[0].deadline.sec",
            "BadConversion",
        ),
        (
            "  relative_file_paths:\n    - b_0.mcap\n",
            "  relative_file_paths: b_0.mcap\n",
            "rosbag2_bagfile_information.relative_file_paths",
            "BadConversion",
        ),
        (
            "  topics_with_message_count:\n",
            "  topics_with_message_count: ~\n  x:\n",
            "rosbag2_bagfile_information.topics_with_message_count",
            "BadConversion",
        ),
    ],
)
def test_minimal_v9_rejections(old, new, field, kind):
    with pytest.raises(Rosbag2DecodeError) as exc:
        R.decode_metadata_yaml(_edit(old, new))
    assert (exc.value.field, exc.value.kind) == (field, kind), str(exc.value)


@pytest.mark.parametrize(
    "old,new",
    [
        ("  message_count: 1\n", '  message_count: "1"\n'),  # yaml-cpp scalars are untyped text
        ("            depth: 10\n", "            depth: 0x0A\n"),  # istream base detection
        (
            "          - history: keep_last\n            depth: 10\n",
            "          - history: unknown\n",
        ),  # depth unread
        (
            "            reliability: reliable\n",
            "            reliability: Reliable\n",
        ),  # -> unknown, no error
        (
            "            avoid_ros_namespace_conventions: false\n",
            "            avoid_ros_namespace_conventions: No\n",
        ),
        ("  custom_data: ~\n", "  custom_data: {a: b, n: 1}\n"),
        ("  ros_distro: jazzy\n", "  ros_distro: ~\n"),  # as<std::string> of Null is "null"
    ],
)
def test_minimal_v9_accepted_variants(old, new):
    R.decode_metadata_yaml(_edit(old, new))


def test_version_gates():
    """Fields are required only from the version that introduced them (yaml.hpp BagMetadata::decode)."""
    doc = yaml.safe_load(MINIMAL_V9)
    info = doc["rosbag2_bagfile_information"]
    tm = info["topics_with_message_count"][0]["topic_metadata"]
    seq = tm["offered_qos_profiles"]

    def dump():
        return yaml.safe_dump(doc, sort_keys=False)

    info["version"] = 7
    with pytest.raises(Rosbag2DecodeError, match="offered_qos_profiles: BadConversion"):
        R.decode_metadata_yaml(dump())  # the sequence form before version 9
    tm["offered_qos_profiles"] = yaml.safe_dump(seq, sort_keys=False)
    del info["ros_distro"]  # from version 8
    m = R.decode_metadata_yaml(dump())
    assert (
        m["ros_distro"] == ""
        and m["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"]
    )
    info["version"] = 6
    del tm["type_description_hash"]  # from version 7
    assert (
        R.decode_metadata_yaml(dump())["topics_with_message_count"][0]["topic_metadata"][
            "type_description_hash"
        ]
        == ""
    )
    info["version"] = 4
    del info["custom_data"], info["files"]  # from versions 6 and 5
    assert R.decode_metadata_yaml(dump())["files"] == []
    info["version"] = 3
    tm["offered_qos_profiles"] = [1, 2]  # not read before version 4
    assert (
        R.decode_metadata_yaml(dump())["topics_with_message_count"][0]["topic_metadata"][
            "offered_qos_profiles"
        ]
        == []
    )


def test_qos_rules():
    inf = {"sec": 9223372036, "nsec": 854775807}
    q = R.decode_qos(
        "{history: 1, depth: 5, reliability: 2, durability: 1, liveliness: 1, "
        "deadline: {sec: 2147483647, nsec: 4294967295}, lifespan: {sec: 0, nsec: 0}, "
        "liveliness_lease_duration: {sec: 2147483647, nsec: 2147483647}, "
        "avoid_ros_namespace_conventions: false}"
    )
    assert q["format"] == 8 and (q["history"], q["depth"], q["reliability"], q["durability"]) == (
        "keep_last",
        5,
        "best_effort",
        "transient_local",
    )
    assert (
        q["deadline"] == inf and q["liveliness_lease_duration"] == inf
    )  # Foxy infinities translated
    assert q["lifespan"] == {"sec": 0, "nsec": 0}
    assert R.to_rclcpp_qos_vector("") == []
    with pytest.raises(Rosbag2DecodeError, match="BadConversion"):
        R.to_rclcpp_qos_vector("history: keep_last")  # a map, not a sequence of maps
    with pytest.raises(Rosbag2DecodeError, match="reliability.*BadConversion"):
        R.decode_qos(
            "{history: 1, depth: 1, reliability: reliable}"
        )  # integer history: integer policies
    assert R.qos_warnings(
        R.decode_qos(
            "{history: keep_all, reliability: x, durability: volatile, liveliness: automatic, deadline: {sec: 0, nsec: 0},"
            " lifespan: {sec: 0, nsec: 0}, liveliness_lease_duration: {sec: 0, nsec: 0},"
            " avoid_ros_namespace_conventions: true}"
        )
    ) == ["reliability: 'unknown'"]


# == 2. our writer's bag, decoded as rosbag2 decodes it ================================================
def test_our_metadata_yaml_decodes(our_bag):
    """``ros2 bag info <dir>`` / ``ros2 bag play <dir>``: MetadataIo::read_metadata."""
    m = R.decode_metadata_yaml((our_bag / "metadata.yaml").read_text())
    assert (
        m["version"] == 9 and m["message_count"] == 3 and m["relative_file_paths"] == ["b_0.mcap"]
    )
    (t,) = m["topics_with_message_count"]
    assert t["message_count"] == 3 and t["topic_metadata"]["name"] == "/x"
    (q,) = t["topic_metadata"]["offered_qos_profiles"]
    assert q["format"] == 9 and R.qos_warnings(q) == []


def test_our_mcap_record_decodes(our_bag):
    """``ros2 bag info b_0.mcap`` and every ``storage->get_metadata()`` (e.g. seek during play):
    MCAPStorage::read_metadata decodes each ``rosbag2`` record's serialized_metadata."""
    records = our_records(our_bag)
    assert records, "no MCAP metadata record named 'rosbag2'"
    for r in records:
        assert "serialized_metadata" in r.metadata
        m = R.decode_serialized_metadata(r.metadata["serialized_metadata"])
        assert m["version"] == 9
    full = R.read_mcap_metadata(str(our_mcap(our_bag)))
    assert (
        full["message_count"] == 3 and full["topics_with_message_count"][0]["message_count"] == 3
    )


def test_our_channel_metadata_decodes(our_bag):
    """Channel ``offered_qos_profiles`` is a YAML *string* (to_rclcpp_qos_vector) in every version."""
    _, summary, _ = mcap_parts(our_mcap(our_bag))
    (ch,) = summary.channels.values()
    (q,) = R.to_rclcpp_qos_vector(ch.metadata["offered_qos_profiles"])
    assert q["format"] == 9 and R.qos_warnings(q) == []


# == 3. same keys and value types as rosbag2's own output =============================================
def test_metadata_yaml_shape_matches_rosbag2(our_bag):
    ours = yaml.safe_load((our_bag / "metadata.yaml").read_text())
    assert shape_diffs(ours, real_v9()) == []


def test_serialized_metadata_shape_matches_rosbag2(our_bag):
    """The record holds the same BagMetadata encoding (mcap_storage.cpp update_metadata:
    YAML::Dump(convert<BagMetadata>::encode(...))) -- without the rosbag2_bagfile_information root."""
    ref = real_v9()["rosbag2_bagfile_information"]
    for r in our_records(our_bag):
        ours = yaml.safe_load(r.metadata["serialized_metadata"])
        assert shape_diffs(ours, ref) == []


def test_qos_entry_shape_matches_rosbag2():
    from rotor_sim.bag import qos_dict

    ref = real_qos_entry()
    assert list(ref) == R.ENCODE_ORDER["qos"]
    for q in (qos_dict(), qos_dict("best_effort", "transient_local", "keep_all", 1)):
        ours = yaml.safe_load(yaml.safe_dump([q], sort_keys=False))[0]
        assert shape_diffs(ours, ref) == []


def test_infinite_durations_as_rosbag2_writes():
    """rosbag2 Jazzy writes an infinite duration as RMW_DURATION_INFINITE {9223372036, 854775807}
    (the real bags: deadline, lifespan, liveliness_lease_duration).  {2147483647, 4294967295} is
    Fast-DDS's Foxy-era value: rosbag2 still reads it as infinite (qos.cpp), but does not write it."""
    from rotor_sim.bag import qos_dict

    q = qos_dict()
    for k in ("deadline", "lifespan", "liveliness_lease_duration"):
        assert q[k] == R.RMW_DURATION_INFINITE, (k, q[k])


def test_channel_metadata_matches_rosbag2(our_bag):
    """Channel metadata: exactly offered_qos_profiles (a YAML string of a sequence of QoS maps,
    written by serialize_rclcpp_qos_vector with version 9 = policy names) and topic_type_hash."""
    _, summary, _ = mcap_parts(our_mcap(our_bag))
    real_meta = REAL_V8_FACTS["channel_metadata"]
    real_list = yaml.safe_load(real_meta["offered_qos_profiles"])
    for ch in summary.channels.values():
        assert set(ch.metadata) == set(real_meta) == {"offered_qos_profiles", "topic_type_hash"}
        assert ch.message_encoding == "cdr"
        assert isinstance(ch.metadata["offered_qos_profiles"], str)
        ours = yaml.safe_load(ch.metadata["offered_qos_profiles"])
        assert isinstance(ours, list) and ours
        # keys as in the real (v8, integer-policy) channel string; types as rosbag2 Jazzy's v9 encoding
        assert [list(q) for q in ours] == [list(real_list[0])] * len(ours)
        assert shape_diffs(ours, [real_qos_entry()]) == []
        assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
        assert len(ch.metadata["topic_type_hash"]) == len(real_meta["topic_type_hash"])
        assert summary.schemas[ch.schema_id].encoding == "ros2msg"


def test_metadata_record_matches_rosbag2(our_bag):
    """The MCAP metadata record: name ``rosbag2``, only ``serialized_metadata`` (ros_distro lives
    inside it; the reader only looks at an extra key spelled ``ROS_DISTRO``), no root key."""
    ours_header = mcap_parts(our_mcap(our_bag))[0]
    assert ours_header.profile == REAL_V8_FACTS["profile"]
    real_keys = {k for _name, keys in REAL_V8_FACTS["records"] for k in keys}
    records = our_records(our_bag)
    assert records
    for r in records:
        assert set(r.metadata) == real_keys == {"serialized_metadata"}
        assert "rosbag2_bagfile_information" not in yaml.safe_load(
            r.metadata["serialized_metadata"]
        )
