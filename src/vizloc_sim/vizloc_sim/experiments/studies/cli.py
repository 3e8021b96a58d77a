"""``python -m vizloc_sim.experiments.studies``: run a tuning study and print its metrics table.

``... studies mcl GROUP [GROUP ...]`` runs groups of :mod:`vizloc_sim.experiments.studies.mcl`;
``... studies bayes --worlds noise30,kidnap30 --settings paper,robust`` (or ``--sweep``) the grid's.
Seeds ``--first-seed`` .. ``--first-seed + --seeds - 1`` (report on seeds you did not tune on),
``--workers`` processes or ``--executor dask://HOST:PORT``. One row per (condition, setting): the
metrics of :func:`vizloc_sim.experiments.report.stats_table`.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from vizloc_msgs_py.errors import VizlocError
from vizloc_sim.experiments.report import stats_table
from vizloc_sim.experiments.runner import executor_for, run
from vizloc_sim.experiments.stats import collect
from vizloc_sim.experiments.studies import bayes, mcl

__all__ = ["main"]


def main(argv: list[str] | None = None) -> int:
    """The command line; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m vizloc_sim.experiments.studies", description=__doc__.split("\n")[0]
    )
    parser.add_argument("study", choices=("mcl", "bayes"), help="which filter's study")
    parser.add_argument(
        "groups", nargs="*", default=[], help=f"mcl: groups of {', '.join(mcl.GROUPS)}, all (default presets)"
    )
    parser.add_argument(
        "--worlds", default="noise30", help=f"bayes: comma-separated, of {', '.join(bayes.WORLDS)}"
    )
    parser.add_argument(
        "--settings", default="paper,robust", help="bayes: comma-separated names of its SETTINGS"
    )
    parser.add_argument("--sweep", action="store_true", help="bayes: the SWEEP grid instead of --settings")
    parser.add_argument("--only", help="bayes --sweep: only settings whose name contains this text")
    parser.add_argument("--seeds", type=int, default=20, help="seeds per condition (default 20)")
    parser.add_argument("--first-seed", type=int, default=0, help="the first seed (default 0)")
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--executor", default="local", help="local, dask or dask://HOST:PORT")
    parser.add_argument("--quiet", action="store_true", help="no progress line")
    args = parser.parse_args(argv)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    try:
        if args.study == "mcl":
            conditions = [c for g in (args.groups or ["presets"]) for c in mcl.group(g)]
        else:
            if args.sweep:
                settings = {k: v for k, v in bayes.SWEEP.items() if not args.only or args.only in k}
            else:
                names = [n.strip() for n in args.settings.split(",") if n.strip()]
                unknown = [n for n in names if n not in bayes.SETTINGS]
                if unknown:
                    raise VizlocError(f"unknown setting {unknown[0]!r}; known: {', '.join(bayes.SETTINGS)}")
                settings = {n: bayes.SETTINGS[n] for n in names}
            worlds = [w.strip() for w in args.worlds.split(",") if w.strip()]
            unknown = [w for w in worlds if w not in bayes.WORLDS]
            if unknown:
                raise VizlocError(f"unknown world {unknown[0]!r}; known: {', '.join(bayes.WORLDS)}")
            conditions = bayes.conditions(worlds, settings)
        seeds = range(args.first_seed, args.first_seed + args.seeds)
        started = time.monotonic()
        executor = None if args.executor == "local" else executor_for(args.executor, args.workers)
        results = run(
            conditions,
            seeds,
            workers=args.workers,
            executor=executor,
            progress=not args.quiet,
            name=args.study,
        )
    except VizlocError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    print(f"{args.study} study, seeds {seeds.start}-{seeds.stop - 1}, {time.monotonic() - started:.0f} s")
    for condition in conditions:
        print(f"\n{condition.name}: {condition.label} [{condition.describe()}]")
        print("\n".join(stats_table(collect([condition], results))))
    return 0
