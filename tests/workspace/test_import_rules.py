"""The import rules of the source tree, checked over every module (no hand-kept list).

- ROS begins where a module says so: only modules whose name ends in ``node`` (the nodes, and
  ``vizloc_msgs_py.ros.node``, what the nodes share) and the modules of ``live`` packages (the live
  demo and soak, which watch a running graph) may import rclpy or an rclpy message package.
  Every other module imports with rclpy and every message package absent, so the offline
  toolchain (make_bag, localize_bag, evaluate, make paper, the studies) runs where numpy and
  rosbags run; a test below runs it so.
- No import circle anywhere, counting the imports inside functions too.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("vizloc_msgs_py", "vizloc_sim", "vizloc_bayes", "vizloc_mcl")

BLOCKER = """
import sys
class Block:
    BLOCKED = ("rclpy", "sensor_msgs", "nav_msgs", "geometry_msgs", "std_msgs", "visualization_msgs",
               "builtin_interfaces", "rosgraph_msgs", "std_srvs", "rcl_interfaces", "diagnostic_msgs",
               "lifecycle_msgs", "tf2_msgs", "launch", "launch_ros")
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in self.BLOCKED:
            raise ImportError(f"blocked for this test: {name}")
        return None
sys.meta_path.insert(0, Block())
"""

IMPORT_ALL = (
    BLOCKER
    + """
import importlib, json, traceback
failures = {}
for name in sys.argv[1:]:
    try:
        importlib.import_module(name)
    except Exception as error:
        failures[name] = f"{type(error).__name__}: {error}"
try:
    import rclpy
    failures["(the blocker)"] = "rclpy imported: the blocker does not work"
except ImportError:
    pass
print(json.dumps(failures))
"""
)


def source_modules() -> dict[str, Path]:
    """Every module of the four packages, by dotted name (``__main__`` modules left out)."""
    modules = {}
    for package in PACKAGES:
        base = ROOT / "src" / package
        for path in sorted((base / package).rglob("*.py")):
            parts = list(path.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__main__":
                continue
            if parts[-1] == "__init__":
                parts = parts[:-1]
            modules[".".join(parts)] = path
    return modules


def may_use_rclpy(name: str) -> bool:
    """The rule: a module named ``*node``, or one in a ``live`` package."""
    parts = name.split(".")
    return parts[-1].endswith("node") or "live" in parts[1:]


def test_the_rule_covers_the_nodes_and_only_them():
    modules = source_modules()
    assert len(modules) > 60
    ros = sorted(name for name in modules if may_use_rclpy(name))
    assert "vizloc_bayes.node" in ros and "vizloc_sim.ros.sim_node" in ros and "vizloc_sim.live.demo" in ros
    assert "vizloc_msgs_py.ros.messages" not in ros and "vizloc_msgs_py.ros.localize_bag" not in ros
    for name in modules:  # a module that imports rclpy at its top must be one the rule allows
        tree = ast.parse(modules[name].read_text(encoding="utf-8"))
        top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
        names = [a.name for n in top if isinstance(n, ast.Import) for a in n.names]
        names += [n.module or "" for n in top if isinstance(n, ast.ImportFrom)]
        if any(m.split(".")[0] == "rclpy" for m in names):
            assert may_use_rclpy(name), name


def test_every_module_outside_the_nodes_imports_without_ros():
    names = [name for name in source_modules() if not may_use_rclpy(name)]
    result = subprocess.run(
        [sys.executable, "-c", IMPORT_ALL, *names], capture_output=True, text=True, timeout=300, check=False
    )
    assert result.returncode == 0, result.stderr[-3000:]
    failures = json.loads(result.stdout.strip().splitlines()[-1])
    assert failures == {}, failures


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The source modules ``name`` imports anywhere in its file (functions included)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            targets = [
                f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base for alias in node.names
            ]
        else:
            continue
        found.update(t for t in targets if t in modules and t != name)
    return found


def test_there_is_no_import_circle():
    modules = source_modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    # Tarjan's strongly connected components: any component of two or more modules is a circle
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    sys.setrecursionlimit(10_000)
    for v in graph:
        if v not in index:
            visit(v)
    assert circles == []


def test_the_circle_check_can_fail(tmp_path):
    """Two modules importing each other (inside a function, as evaluate and report once did) are found."""
    a, b = tmp_path / "a.py", tmp_path / "b.py"
    a.write_text("def f():\n    from pkg import b\n", encoding="utf-8")
    b.write_text("from pkg.a import f\n", encoding="utf-8")
    modules = {"pkg.a": a, "pkg.b": b}
    assert _imports("pkg.a", a, modules) == {"pkg.b"} and _imports("pkg.b", b, modules) == {"pkg.a"}


OFFLINE = (
    BLOCKER
    + """
from pathlib import Path
out = Path(sys.argv[1])
from vizloc_sim.tools import make_bag
from vizloc_bayes import localize_bag as bayes_bag
from vizloc_mcl import localize_bag as mcl_bag
from vizloc_sim.evaluation import cli as evaluate
from vizloc_sim.experiments import paper
from vizloc_sim.experiments.studies import cli as studies
walk = str(out / "walk")
assert make_bag.main([walk, "--seed", "3", "--steps", "6", "--motion-noise", "0.1"]) == 0
assert bayes_bag.main([walk, "--out", str(out / "bayes"), "--quiet"]) == 0
assert mcl_bag.main([walk, "--out", str(out / "mcl"), "--quiet", "-p", "n_samples=300"]) == 0
assert evaluate.main([walk, str(out / "bayes"), str(out / "mcl"), "--out", str(out / "report")]) == 0
assert paper.main(["--out", str(out / "paper"), "--only", "mcl_ideal", "--seeds", "1", "--steps", "4", "--workers", "1", "--quiet"]) == 0
assert studies.main(["mcl", "presets", "--seeds", "1", "--workers", "1", "--quiet"]) in (0,)
print("offline toolchain ran without rclpy")
"""
)


@pytest.mark.slow
def test_the_offline_toolchain_runs_without_rclpy(tmp_path):
    result = subprocess.run(
        [sys.executable, "-c", OFFLINE, str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert result.returncode == 0, (result.stdout[-2000:], result.stderr[-3000:])
    assert "offline toolchain ran without rclpy" in result.stdout
    assert (tmp_path / "report" / "fig2_bayes_belief.png").is_file()  # the belief was recorded offline
