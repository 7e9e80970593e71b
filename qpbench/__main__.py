"""``python -m qpbench``: the ``qpbench`` command."""

import sys

from .cli import main

sys.exit(main())
