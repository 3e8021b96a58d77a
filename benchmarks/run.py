"""``make bench``: every speed benchmark in one run, single-threaded, and its check against the baseline.

Each ``benchmarks/bench_*.py`` module provides ``run() -> list[benchrows.Row]``; this script runs them in
one process, one after the other (so ratios between rows come from the same run on the same machine
state), prints the rows, writes ``reports/bench/latest.md`` (the table) and ``latest.json`` (every row,
the machine, the commit, the date), and compares every row's ratio to its in-run reference with
``benchmarks/baseline.json``: it exits non-zero naming every ratio more than 1.5x behind (the limits and
how they were set are in that file), or where a benchmark failed.

``--write-baseline`` (re)writes the baseline from ``--runs`` fresh runs one after the other (default 3:
the spread of each ratio over them is its slack), or from the ``--from`` JSON files of earlier runs
(``--extend``: added to the baseline's recorded runs, for more of the spread);
``--slow module:attr=FACTOR`` runs that function FACTOR times as long (a busy wait after each call),
to check the baseline end to end without touching the code; ``--tiny`` runs the few-second sizes.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from benchrows import (  # noqa: E402
    Row,
    baseline_from_runs,
    compare,
    extend_baseline,
    machine,
    markdown,
    read_baseline,
    rows_from_json,
    rows_to_json,
    slowed,
)

#: Where ``make bench`` writes its report, and the baseline it is held to.
OUT = HERE.parent / "reports" / "bench"
BASELINE = HERE / "baseline.json"

#: The few-second sizes of each module (``--tiny``; what the tests run).
TINY: dict[str, dict[str, Any]] = {
    "bench_bayes": {
        "steps": 3,
        "maps": ("robocup",),
        "reference": False,
        "spl": "spl:scale=0.25",
        "spl_steps": 3,
    },
    "bench_camera": {"sizes": ((320, 240),), "rounds": 1, "count": 3, "frames": 2, "stream_steps": 2},
    "bench_mcl": {"sizes": (200,), "repeats": 2, "walks": 1, "rounds": 3, "spl": ("spl:scale=0.25", 6.0)},
    "bench_outputs": {"images": 3, "sizes": (300,)},
}


def run_modules(
    names: Sequence[str] | None = None, tiny: bool = False
) -> tuple[dict[str, list[Row]], list[str]]:
    """The rows of each benchmark module (all, or ``names``), and the modules that failed, with why."""
    sections: dict[str, list[Row]] = {}
    failed: list[str] = []
    for path in sorted(HERE.glob("bench_*.py")):
        if names is not None and path.stem not in names:
            continue
        spec = importlib.util.spec_from_file_location(path.stem, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[path.stem] = module  # as an import would (dataclasses look their module up)
        started = time.perf_counter()
        try:
            spec.loader.exec_module(module)
            rows = module.run(**(TINY.get(path.stem, {}) if tiny else {}))
        except Exception as error:  # report and go on with the other benchmarks
            print(f"{path.stem}: failed: {error}", flush=True)
            failed.append(f"{path.stem}: {error}")
            continue
        sections[path.stem] = rows
        for row in rows:
            p99 = "" if row.p99 is None else f"{row.p99:10.3f}"
            ratio = "" if row.ratio is None else f"{row.ratio:8.3f}x"
            print(f"{row.label:<90} {row.median:>10.3f} {row.unit:<3}{p99:>11}{ratio:>10}", flush=True)
        print(f"  ({path.stem} took {time.perf_counter() - started:.1f} s)", flush=True)
    return sections, failed


def all_rows(sections: dict[str, list[Row]]) -> list[Row]:
    return [row for rows in sections.values() for row in rows]


def _parse_slow(text: str) -> tuple[str, float]:
    target, _, factor = text.rpartition("=")
    try:
        return target, float(factor)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected module:attr=FACTOR, got {text!r}") from None


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="vizloc's speed benchmarks (make bench).")
    parser.add_argument("--out", type=Path, default=OUT, help="directory of latest.md and latest.json")
    parser.add_argument("--baseline", type=Path, default=BASELINE, help="the baseline ratios")
    parser.add_argument("--only", nargs="+", metavar="MODULE", help="run only these bench_* modules")
    parser.add_argument("--tiny", action="store_true", help="the few-second sizes (untimed smoke run)")
    parser.add_argument(
        "--slow",
        type=_parse_slow,
        action="append",
        default=[],
        metavar="MODULE:ATTR=FACTOR",
        help="run that function FACTOR times as long (checks the baseline end to end)",
    )
    parser.add_argument("--no-check", action="store_true", help="do not compare with the baseline")
    parser.add_argument("--write-baseline", action="store_true", help="(re)write the baseline")
    parser.add_argument("--runs", type=int, default=3, help="with --write-baseline: fresh runs to take")
    parser.add_argument(
        "--from", dest="sources", nargs="+", type=Path, help="with --write-baseline: latest.json files to use"
    )
    parser.add_argument(
        "--extend",
        action="store_true",
        help="with --write-baseline: add the runs to the baseline's recorded ones instead of replacing them",
    )
    args = parser.parse_args(argv)
    if args.write_baseline:
        return write_baseline(args)

    started = time.perf_counter()
    info = machine()
    print(
        f"vizloc benchmarks  {info['cpu']}  {info['cores']} cores  load {info['load_average'][0]:.2f}  "
        f"python {info['python']}  commit {info['commit'][:10]}  single-threaded",
        flush=True,
    )
    print(f"{'benchmark':<90} {'median':>10}    {'p99':>10} {'ratio':>9}")
    with contextlib.ExitStack() as stack:
        for target, factor in args.slow:
            stack.enter_context(slowed(target, factor))
        sections, failed = run_modules(args.only, args.tiny)
    took = time.perf_counter() - started
    info["took_s"] = round(took, 1)
    info["load_average_end"] = list(os.getloadavg())
    if args.slow:
        info["slowed"] = [f"{target} x{factor:g}" for target, factor in args.slow]
    baseline = None if args.no_check else read_baseline(args.baseline)
    check = None if baseline is None else compare(all_rows(sections), baseline)
    args.out.mkdir(parents=True, exist_ok=True)
    data = rows_to_json(sections, info)
    if check is not None:
        data["check"] = {"behind": check.messages(), "new": check.new, "missing": check.missing}
    (args.out / "latest.json").write_text(json.dumps(data, indent=1) + "\n")
    (args.out / "latest.md").write_text(markdown(sections, info, check, took) + "\n")
    print(f"wrote {args.out / 'latest.md'} and latest.json ({took / 60:.1f} min)")
    status = 1 if failed else 0
    if check is not None:
        if check.new:
            print(f"{len(check.new)} ratio(s) without a baseline (not checked): {', '.join(check.new)}")
        if check.missing and not (args.only or args.tiny):
            print(f"{len(check.missing)} baseline ratio(s) not in this run: {', '.join(check.missing)}")
        if check.behind:
            print(f"{len(check.behind)} ratio(s) more than 1.5x behind the baseline ({args.baseline}):")
            for message in check.messages():
                print(f"  {message}")
            status = 1
        else:
            print(f"every ratio within its baseline limit ({args.baseline})")
    elif not args.no_check:
        print(f"no baseline at {args.baseline}: ratios not checked")
    for failure in failed:
        print(f"failed: {failure}")
    return status


def write_baseline(args: argparse.Namespace) -> int:
    """The baseline from ``args.sources``, or from ``args.runs`` fresh runs of this script."""
    sources: list[Path] = list(args.sources or [])
    with tempfile.TemporaryDirectory() as tmp:
        if not sources:
            for index in range(args.runs):
                out = Path(tmp) / f"run{index}"
                command = [sys.executable, __file__, "--no-check", "--out", str(out)]
                if args.only:
                    command += ["--only", *args.only]
                if args.tiny:
                    command.append("--tiny")
                print(f"baseline run {index + 1} of {args.runs}: {' '.join(command)}", flush=True)
                subprocess.run(command, check=True)
                sources.append(out / "latest.json")
            args.out.mkdir(parents=True, exist_ok=True)
            for name in ("latest.md", "latest.json"):  # the last run is the latest
                (args.out / name).write_text((sources[-1].parent / name).read_text())
        loaded = [json.loads(path.read_text()) for path in sources]
        runs = [all_rows(rows_from_json(data)) for data in loaded]
        commits = [data["machine"].get("commit", "") for data in loaded]
        if len(set(commits)) > 1:  # another change landed between the runs: say so, keep every commit
            print(
                f"note: the runs are of different commits: {', '.join(c[:10] for c in commits)}",
                file=sys.stderr,
            )
        keys = ("commit", "modified", "date", "load_average", "took_s")
        sources = [{key: data["machine"].get(key) for key in keys} for data in loaded]
        recorded = read_baseline(args.baseline) if args.extend else None
        if args.extend and recorded is None:
            print(f"--extend: no baseline at {args.baseline}", file=sys.stderr)
            return 1
        if recorded is not None:
            baseline = extend_baseline(recorded, runs, loaded[-1]["machine"])
            baseline["sources"] = [*recorded.get("sources", []), *sources]
        else:
            baseline = baseline_from_runs(runs, loaded[-1]["machine"])
            baseline["sources"] = sources
    args.baseline.write_text(json.dumps(baseline, indent=1) + "\n")
    print(
        f"wrote {args.baseline}: {len(baseline['ratios'])} ratios from {len(runs)} runs of {commits.pop()[:10]}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
