"""``python -m vizloc_sim.experiments.studies``."""

from __future__ import annotations

import sys

from vizloc_sim.experiments.studies.cli import main

sys.exit(main())
