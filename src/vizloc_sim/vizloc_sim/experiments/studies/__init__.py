"""The tuning studies as condition tables for the one runner: :mod:`.bayes` and :mod:`.mcl`.

``python -m vizloc_sim.experiments.studies --help``.
"""

from __future__ import annotations

__all__: list[str] = []
