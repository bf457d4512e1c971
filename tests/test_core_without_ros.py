"""The core imports and runs with rclpy unavailable."""

import ast
import subprocess
import sys
from pathlib import Path

import rotor_sim

PKG = Path(rotor_sim.__file__).resolve().parent
#: The core is every module outside rotor_sim/nodes/ (the ROS adapters live there, nowhere else).
CORE = sorted(PKG.glob("*.py"))

BLOCKER = """
import sys, importlib.abc
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == 'rclpy' or name.startswith('rclpy.') or name.endswith('_msgs') or '_msgs.' in name:
            raise ImportError('blocked for the test: ' + name)
sys.meta_path.insert(0, Block())
"""


def test_nodes_are_the_only_ros_modules():
    ros_users = set()
    for path in PKG.rglob("*.py"):
        if any(
            _imports(path, prefix)
            for prefix in ("rclpy", "sensor_msgs", "std_msgs", "diagnostic_msgs")
        ):
            ros_users.add(path.parent.name)
    assert ros_users == {"nodes"}


def _imports(path, prefix):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import) and any(a.name.startswith(prefix) for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(prefix):
            return True
    return False


def test_no_core_module_imports_rclpy():
    for path in CORE:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for n in names:
                assert not n.startswith("rclpy"), f"{path.name} imports {n}"


def test_core_runs_with_rclpy_blocked():
    mods = ", ".join(f"rotor_sim.{p.stem}" for p in CORE if p.stem not in ("__init__", "__main__"))
    code = (
        BLOCKER
        + f"""
import importlib
for m in "{mods}".split(", "):
    importlib.import_module(m)
from rotor_sim.cases import resolve_run
from rotor_sim.simulation import run
cfg = resolve_run(2, 'cavitated', dict(duration=0.01))
s = run(cfg.params, cfg.bearing, cfg.dt, cfg.duration)
assert len(s) == 11 and s.error is None
assert 'rclpy' not in sys.modules
print('ok')
"""
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().endswith("ok")
