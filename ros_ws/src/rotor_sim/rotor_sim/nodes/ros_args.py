"""Check ``--ros-args`` before rcl sees them, so that a mistake is one clear line (no rclpy here).

rcl's own parser answers a malformed rule with an error log line, a C source
location and an exception, and a parameter file that is not YAML with a
traceback from inside rclpy.  This pass applies rcl's grammar (the flags of
``rcl/src/rcl/arguments.c``, ROS 2 Jazzy) to the command line and checks each
parameter file the way rcl_yaml_param_parser needs it (a YAML mapping of
node names to ``ros__parameters``), and raises :class:`RosArgsError` with one
line naming the argument.  Valid arguments pass through unchanged to rcl.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from ..errors import RotorSimError

#: Flags that take one value (rcl arguments.c, Jazzy).
VALUE_FLAGS = {
    "-p",
    "--param",
    "-r",
    "--remap",
    "--params-file",
    "--log-level",
    "--log-file-name",
    "-e",
    "--enclave",
    "--log-config-file",
}
#: Flags that stand alone.
SWITCHES = {
    "--enable-rosout-logs",
    "--disable-rosout-logs",
    "--enable-stdout-logs",
    "--disable-stdout-logs",
    "--enable-external-lib-logs",
    "--disable-external-lib-logs",
    "--log-disable-rosout",
    "--log-disable-stdout",
    "--log-disable-external-lib",
    "--log-enable-rosout",
    "--log-enable-stdout",
    "--log-enable-external-lib",
    "--log-stdout-disable",
    "--log-rosout-disable",
}


class RosArgsError(RotorSimError):
    """A ``--ros-args`` argument rcl would refuse."""


def check_ros_args(argv: list[str]) -> None:
    """Raise :class:`RosArgsError` for the first malformed ``--ros-args`` argument of ``argv``."""
    i = 0
    inside = False
    while i < len(argv):
        a = argv[i]
        if a == "--ros-args":
            inside = True
        elif a == "--" and inside:
            inside = False
        elif inside:
            if a in SWITCHES:
                pass
            elif a in VALUE_FLAGS:
                if i + 1 >= len(argv) or argv[i + 1] in ("--", "--ros-args"):
                    raise RosArgsError(f"{a} needs a value (e.g. {_example(a)})")
                i += 1
                _check_value(a, argv[i])
            else:
                raise RosArgsError(
                    f"unknown --ros-args argument {a!r}; use -p NAME:=VALUE, -r FROM:=TO, "
                    "--params-file FILE or --log-level LEVEL"
                )
        i += 1


def _example(flag: str) -> str:
    return {
        "-p": "-p case:=2",
        "--param": "--param case:=2",
        "-r": "-r __ns:=/rig2",
        "--remap": "-r __ns:=/rig2",
        "--params-file": "--params-file my_params.yaml",
        "--log-level": "--log-level debug",
    }.get(flag, f"{flag} X")


def _check_value(flag: str, value: str) -> None:
    if flag in ("-p", "--param", "-r", "--remap"):
        name, sep, rhs = value.partition(":=")
        if not sep or not name or not rhs:
            raise RosArgsError(f"{flag} {value!r}: expected NAME:=VALUE (e.g. {_example(flag)})")
        if flag in ("-p", "--param"):
            try:
                yaml.safe_load(rhs)
            except yaml.YAMLError:
                raise RosArgsError(
                    f"{flag} {value!r}: the value is not a YAML scalar or list"
                ) from None
    elif flag == "--params-file":
        check_params_file(Path(value))


def check_params_file(path: Path) -> None:
    """A parameter file as rcl_yaml_param_parser needs it: ``{node: {ros__parameters: {...}}}``."""
    if not path.is_file():
        raise RosArgsError(f"--params-file {path}: no such file")
    try:
        data = yaml.safe_load(path.read_bytes().decode("utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        raise RosArgsError(
            f"--params-file {path}: not a YAML text file ({type(exc).__name__})"
        ) from None
    except OSError as exc:
        raise RosArgsError(f"--params-file {path}: cannot read it ({exc.strerror})") from None
    if not isinstance(data, dict) or not data:
        raise RosArgsError(
            f"--params-file {path}: expected a mapping of node names to "
            f"{{ros__parameters: {{...}}}}, got {type(data).__name__}"
        )
    for node, body in data.items():
        if not _holds_parameters(body):
            raise RosArgsError(
                f"--params-file {path}: {node!r} needs a 'ros__parameters:' mapping "
                "(directly, or under namespaces)"
            )


def _holds_parameters(body) -> bool:
    # a node entry, or a namespace entry holding node entries
    if not isinstance(body, dict) or not body:
        return False
    if "ros__parameters" in body:
        return isinstance(body["ros__parameters"], dict)
    return all(_holds_parameters(v) for v in body.values())
