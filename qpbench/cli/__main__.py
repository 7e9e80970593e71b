"""``python -m qpbench.cli``."""

import sys

from . import main

sys.exit(main())
