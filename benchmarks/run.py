"""``make bench``: every speed benchmark in one run, single-threaded, medians.

Each ``benchmarks/bench_*.py`` module provides ``run() -> list[tuple[str, float]]``
(label, value); this script runs them in one process, one after the other, and prints
one table, so ratios between rows come from the same run on the same machine state.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
    os.environ[_var] = "1"

import importlib.util  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402


def main() -> int:
    here = Path(__file__).resolve().parent
    modules = sorted(here.glob("bench_*.py"))
    if not modules:
        print("no benchmarks/bench_*.py found", file=sys.stderr)
        return 1
    print(f"vizloc benchmarks  python {platform.python_version()}  {platform.machine()}  single-threaded")
    print(f"{'benchmark':<60} {'value':>12}")
    failed = False
    for path in modules:
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        assert spec.loader is not None
        started = time.perf_counter()
        try:
            spec.loader.exec_module(module)
            rows = module.run()
        except Exception as error:  # report and go on with the other benchmarks
            print(f"{path.stem}: failed: {error}")
            failed = True
            continue
        for label, value in rows:
            print(f"{label:<60} {value:>12.3f}")
        print(f"  ({path.stem} took {time.perf_counter() - started:.1f} s)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
