"""The demo's process orchestration stops every process it started, also on failure; the launch file ships."""

from __future__ import annotations

import ast
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from vizloc_sim.live import demo, graph
from vizloc_sim.live.graph import Graph, GraphError

SLEEPER = "import os, sys, time; open(sys.argv[1], 'w').write(str(os.getpid())); time.sleep(120)"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie is dead for our purposes
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _script(tmp_path: Path, name: str, body: str) -> Path:
    path = tmp_path / name
    path.write_text(f"#!{sys.executable}\n{body}\n")
    path.chmod(0o755)
    return path


def _all_dead(pids: list[int], timeout: float = 5.0) -> bool:
    """Whether every process is gone within ``timeout`` (a killed process takes a moment to exit)."""
    deadline = time.monotonic() + timeout
    while any(_alive(p) for p in pids):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)
    return True


def _pids(tmp_path: Path, count: int = 1) -> list[int]:
    """The pids written to ``tmp_path/*.pid``, once at least ``count`` files hold one (at most 10 s)."""
    deadline = time.monotonic() + 10
    files: list[Path] = []
    while time.monotonic() < deadline:
        files = sorted(tmp_path.glob("*.pid"))
        if len(files) >= count and all(f.read_text() for f in files):
            break
        time.sleep(0.05)
    return [int(f.read_text()) for f in files]


def test_graph_stops_everything_when_one_process_fails(tmp_path):
    pids = []
    with pytest.raises(GraphError, match="failing exited with status 3"):
        with Graph(tmp_path / "logs") as graph:
            for name in ("a", "b"):
                graph.start(name, [sys.executable, "-c", SLEEPER, str(tmp_path / f"{name}.pid")])
            graph.start("failing", [sys.executable, "-c", "import sys; print('boom'); sys.exit(3)"])
            pids = _pids(tmp_path, count=2)  # both sleepers started (they may lag under load)
            assert len(pids) == 2 and all(_alive(p) for p in pids)
            graph.sleep(10.0)  # raises as soon as 'failing' ends
    assert _all_dead(pids)
    assert "boom" in (tmp_path / "logs" / "failing.log").read_text()


def test_graph_kills_a_process_that_ignores_sigint_and_its_children(tmp_path):
    stubborn = (
        "import signal, subprocess, sys, time\n"
        "signal.signal(signal.SIGINT, signal.SIG_IGN)\n"
        f"subprocess.Popen([sys.executable, '-c', {SLEEPER!r}, sys.argv[1] + '.child.pid'])\n"
        "open(sys.argv[1], 'w').write(str(__import__('os').getpid()))\n"
        "time.sleep(120)"
    )
    with Graph(tmp_path / "logs") as graph:
        process = graph.start("stubborn", [sys.executable, "-c", stubborn, str(tmp_path / "s.pid")])
        pids = _pids(tmp_path, count=2)
        started = time.monotonic()
        graph.stop(process, timeout=0.5)
        assert time.monotonic() - started < 10
    assert _all_dead(pids)
    assert graph.failures() == [process]  # killed by SIGTERM: a non-zero status is reported


def test_graph_stops_everything_on_an_exception(tmp_path):
    with pytest.raises(RuntimeError, match="bug"):
        with Graph(tmp_path / "logs") as graph:
            graph.start("a", [sys.executable, "-c", SLEEPER, str(tmp_path / "a.pid")])
            pids = _pids(tmp_path)
            raise RuntimeError("bug")
    assert pids and _all_dead(pids)


@pytest.mark.ros
def test_demo_exits_nonzero_and_leaves_no_process_when_a_node_fails(tmp_path, capsys, monkeypatch):
    sleeper = _script(tmp_path, "sleeper", f"import sys\nexec({SLEEPER!r})")
    # the failing node waits (at most 10 s) for a sleeper to have started, so the test sees what the demo stops
    failing = _script(
        tmp_path,
        "failing",
        "import os, sys, time\n"
        "deadline = time.monotonic() + 10\n"
        "while not os.path.exists('--ros-args') and time.monotonic() < deadline:\n"
        "    time.sleep(0.05)\n"
        "print('bayes_node: cannot start')\nsys.exit(2)",
    )
    names = {"record": sleeper, "mcl_node": sleeper, "bayes_node": failing, "sim_node": sleeper}
    argv = ["--out", str(tmp_path / "out"), "--startup-timeout", "20"]
    for name, path in names.items():
        argv += ["--executable", f"{name}={path}"]
    # each sleeper writes its pid to the first argument it is given (record: the bag path; nodes: '--ros-args')
    monkeypatch.chdir(tmp_path)
    status = demo.main(argv)
    err = capsys.readouterr().err
    assert status == 1
    assert "bayes_node exited with status 2" in err and "cannot start" in err
    pid_files = [tmp_path / "out" / "bag", tmp_path / "--ros-args"]
    pids = [int(p.read_text()) for p in pid_files if p.is_file() and p.read_text()]
    assert pids, "the sleepers never started"
    assert _all_dead(pids)


@pytest.mark.ros
def test_demo_sigterm_stops_every_process(tmp_path):
    sleeper = _script(tmp_path, "sleeper", f"import sys\nexec({SLEEPER!r})")
    argv = [
        sys.executable,
        "-m",
        "vizloc_sim.live.demo",
        "--out",
        str(tmp_path / "out"),
        "--localizers",
        "paper/mcl",
    ]
    for name in ("record", "mcl_node", "sim_node"):
        argv += ["--executable", f"{name}={sleeper}"]
    child = subprocess.Popen(argv, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        pid_files = [tmp_path / "out" / "bag", tmp_path / "--ros-args"]
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not all(p.is_file() and p.read_text() for p in pid_files):
            time.sleep(0.1)
        pids = [int(p.read_text()) for p in pid_files]
        assert all(_alive(p) for p in pids)
        child.send_signal(signal.SIGTERM)
        _, err = child.communicate(timeout=20)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == 130, err
    assert "interrupted" in err
    assert _all_dead(pids)


def test_launch_file_is_installed_parses_and_names_existing_executables():
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    path = Path(get_package_share_directory("vizloc_sim")) / "launch" / "vizloc.launch.py"
    assert path.is_file()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    functions = {node.name for node in ast.walk(tree) if isinstance(node, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    named = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "Node":
            keywords = {k.arg: k.value.value for k in node.keywords if isinstance(k.value, ast.Constant)}
            named.append((keywords["package"], keywords["executable"]))
    assert sorted(named) == [
        ("vizloc_bayes", "bayes_node"),
        ("vizloc_mcl", "mcl_node"),
        ("vizloc_sim", "sim_node"),
    ]
    for package, executable in [*named, ("vizloc_sim", "record")]:
        assert os.access(Path(get_package_prefix(package)) / "lib" / package / executable, os.X_OK), (
            executable
        )
    # preset:=best|paper picks the parameter files, both installed
    text = path.read_text(encoding="utf-8")
    assert 'LaunchConfiguration("preset")' in text and '"preset": (\n            "best",' in text
    for package, method in (("vizloc_bayes", "bayes"), ("vizloc_mcl", "mcl")):
        for name in (f"{method}.yaml", f"{method}_paper.yaml"):
            assert (Path(get_package_share_directory(package)) / "config" / name).is_file(), name
    # the demo starts the same executables
    assert {f"{p}/{e}" for p, e in named} <= {f"{graph.PACKAGES[e]}/{e}" for e in graph.PACKAGES}


@pytest.mark.ros
@pytest.mark.slow
def test_the_demo_compares_the_four_localizers_live(tmp_path):
    """The real graph, briefly: four localizer nodes in /paper and /best, one table row each."""
    argv = [sys.executable, "-m", "vizloc_sim.live.demo", "--out", str(tmp_path / "out"), "--steps", "6"]
    argv += ["--rate", "3"]
    result = subprocess.run(argv, capture_output=True, text=True, timeout=240, check=False)
    assert result.returncode == 0, (result.stdout[-3000:], result.stderr[-3000:])
    rows = [line.split() for line in result.stdout.splitlines() if line.startswith(("paper/", "best/"))]
    assert sorted(row[0] for row in rows) == ["best/bayes", "best/mcl", "paper/bayes", "paper/mcl"]
    assert all(row[1] == "6" for row in rows)  # every localizer estimated every image
    assert "first image within the tolerance" in result.stdout
    assert (tmp_path / "out" / "report" / "errors.png").stat().st_size > 1000
    params = (tmp_path / "out" / "params" / "paper_mcl.yaml").read_text(encoding="utf-8")
    assert "/paper/mcl_node:" in params and "n_samples: 1000" in params
    broadcasting = [
        name
        for name in ("paper_bayes", "best_bayes", "paper_mcl", "best_mcl")
        if "tf_broadcast: true" in (tmp_path / "out" / "params" / f"{name}.yaml").read_text(encoding="utf-8")
    ]
    assert broadcasting == ["best_mcl"]  # one map -> odom on /tf, not four


def test_the_demo_without_an_ament_prefix_refuses_in_one_line():
    env = {k: v for k, v in os.environ.items() if k != "AMENT_PREFIX_PATH"}
    result = subprocess.run(
        [sys.executable, "-m", "vizloc_sim.live.demo", "--steps", "1"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert result.returncode != 0 and "Traceback" not in result.stderr, result.stderr
    lines = [line for line in (result.stdout + result.stderr).splitlines() if "AMENT_PREFIX_PATH" in line]
    assert len(lines) == 1 and "make demo" in lines[0], result.stdout + result.stderr
