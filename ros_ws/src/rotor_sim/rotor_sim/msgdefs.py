"""ROS 2 message definitions as rosbag2 stores them, from the installed ``.msg`` files (no rclpy).

A bag's ``ros2msg`` schema is the type's ``.msg`` text followed by every type
it depends on, each after a line of 80 ``=`` and ``MSG: pkg/Name``.  The RIHS01
type hash comes from the ``.json`` type description installed beside the
``.msg`` file.
"""

from __future__ import annotations

import json
import os
import sys
from functools import lru_cache
from pathlib import Path

from .errors import RotorSimError

PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}
SEPARATOR = "=" * 80


class MessageDefinitionError(RotorSimError):
    """A message type's definition cannot be found."""


def _share_dirs() -> list[Path]:
    dirs = [
        Path(p) / "share" for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p
    ]
    dirs.append(Path(sys.prefix) / "share")
    dirs.append(Path("/opt/ros/jazzy/share"))
    return dirs


def _find(pkg: str, name: str, suffix: str) -> Path:
    for d in _share_dirs():
        f = d / pkg / "msg" / f"{name}{suffix}"
        if f.is_file():
            return f
    raise MessageDefinitionError(
        f"cannot find {pkg}/msg/{name}{suffix} in {', '.join(map(str, _share_dirs()))}"
    )


def _split(typename: str) -> tuple[str, str]:
    parts = typename.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise MessageDefinitionError(f"not a message type name: {typename!r}")


def _deps(pkg: str, text: str) -> list[str]:
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        tokens = line.split()
        if len(tokens) < 2 or "=" in tokens[1] or (len(tokens) > 2 and tokens[2].startswith("=")):
            continue  # constants
        t = tokens[0].split("[", 1)[0]
        t = t.split("<=", 1)[0]
        if t in PRIMITIVES or t.startswith(("string<", "wstring<")):
            continue
        if t == "Header":
            t = "std_msgs/Header"
        elif "/" not in t:
            t = f"{pkg}/{t}"
        out.append(t)
    return out


@lru_cache(maxsize=64)
def definition(typename: str) -> str:
    """Full ``ros2msg`` text of ``pkg/msg/Name`` with its dependencies, as rosbag2 writes it."""
    pkg, name = _split(typename)
    main = _find(pkg, name, ".msg").read_text()
    seen: list[str] = []

    def visit(p: str, text: str) -> None:
        for dep in _deps(p, text):
            if dep not in seen:
                seen.append(dep)
                dp, dn = _split(dep)
                visit(dp, _find(dp, dn, ".msg").read_text())

    visit(pkg, main)
    parts = [main.rstrip("\n")]
    for dep in seen:
        dp, dn = _split(dep)
        parts.append(
            f"{SEPARATOR}\nMSG: {dp}/{dn}\n" + _find(dp, dn, ".msg").read_text().rstrip("\n")
        )
    return "\n".join(parts) + "\n"


@lru_cache(maxsize=64)
def type_hash(typename: str) -> str:
    """RIHS01 hash of the type, or '' when its type description is not installed."""
    pkg, name = _split(typename)
    try:
        data = json.loads(_find(pkg, name, ".json").read_text())
    except (MessageDefinitionError, ValueError):
        return ""
    for item in data.get("type_hashes", []):
        if item.get("type_name") == f"{pkg}/msg/{name}":
            return item.get("hash_string", "")
    return ""
