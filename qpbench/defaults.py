"""Defaults shared by the library and every command, defined once (and light to import).

The tolerances themselves are in :mod:`qpbench.tolerances`; this module holds the choices a
command makes when it is not told: which profile, how many timed solves, the solver that time
ratios divide by, the slowdown that ``qpbench check`` accepts and the export formats.
"""

from __future__ import annotations

#: Profile of the commands that solve at one accuracy (check, baseline, simulate, bench, ...).
#: ``qpbench run`` solves at every profile unless told otherwise.
DEFAULT_PROFILE = "mid"
#: Timed solves per result, after one warm-up solve (their median is reported).
DEFAULT_REPEATS = 5
#: Solver whose wall time the time ratios divide by (fast, exact on small QPs).
ANCHOR = "daqp"
#: Paired rounds per problem of the speed check (each: one solve of the solver, one of the anchor).
SPEED_ROUNDS = 11
#: Default largest accepted growth of a time ratio against the baseline (1.5: 50 % slower).
MAX_SLOWDOWN = 1.5
#: Most episodes a study may have unless told otherwise (``qpbench sweep --max-episodes``): a
#: 10^6-point grid took 736 MB before its first episode, a count of 10^8 draws 3.4 GB.
MAX_EPISODES = 100_000
#: Most timed solves per result (``--repeats``): more is a typo, not a measurement.
MAX_REPEATS = 10_000
#: Formats of ``qpbench export``.
EXPORT_FORMATS = ("npz", "mat", "parquet")
