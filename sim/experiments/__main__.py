"""`python -m sim.experiments`: the study's command line (sim/experiments/study.py)."""

import sys

from sim.experiments.study import main

sys.exit(main())
