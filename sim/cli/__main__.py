"""``python -m sim.cli``: the ``qfree`` command."""

import sys

from sim.cli import main

sys.exit(main())
