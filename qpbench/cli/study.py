"""``qpbench sweep``: a study's closed-loop episodes over a grid and random samples of parameters."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..defaults import MAX_EPISODES
from .common import add_cluster_options, add_command, check_engine, positive_float, positive_int, writable_dir

EXAMPLE = (
    "qpbench sweep studies/ch4_monte_carlo.toml --out results/studies\n"
    "  qpbench sweep --scenario ch4-single-obstacle --solver network --grid eps=1e-3,1e-2 "
    "--criterion 'min_obstacle_distance >= 0.099' --duration 5"
)


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a study (its file, amended by the flags); print one line per scenario and solver."""
    import os
    from pathlib import Path

    from ..problems.experiments.study import StudyError, load_study, study_from_dict
    from ..problems.experiments.sweep import SWEEPS, run_sweep, summarize_sweep, summary_view
    from ..results import write_frame
    from ..summary import terminal_table

    check_engine(args)
    loaded: dict[str, Any] = load_study(args.study, None).as_dict() if args.study else {"name": "sweep"}
    data = {key: value for key, value in loaded.items() if value not in (None, [], {}, "")}
    for flag, key in (("scenario", "scenarios"), ("solver", "solvers"), ("claim", "claims"), ("criterion", "criteria")):
        if getattr(args, flag):
            data[key] = getattr(args, flag)
    for flag, key in (("name", "name"), ("duration", "duration"), ("reference", "reference"), ("profile", "profile")):
        if getattr(args, flag) is not None:
            data[key] = getattr(args, flag)
    if args.grid:
        data["grid"] = {**data.get("grid", {}), **dict(_assignment("--grid", text, _grid_values) for text in args.grid)}
    random: dict[str, Any] = dict(data.get("random", {}))
    if args.random:
        random.update(_assignment("--random", text, _distribution) for text in args.random)
    for flag in ("count", "seed"):
        if getattr(args, flag) is not None:
            random[flag] = getattr(args, flag)
    if random:
        data["random"] = random
    try:
        study = study_from_dict(data, args.max_episodes)
    except StudyError as error:
        raise StudyError(f"{args.study or 'the sweep flags'}: {error}") from None
    serial = args.scheduler or args.in_process
    workers = args.workers if args.workers is not None else (0 if serial else os.cpu_count() or 1)
    frame = run_sweep(study, args.out, workers, args.scheduler, batch=args.batch, in_process=args.in_process)
    summary = summarize_sweep(study, frame)
    directory = Path(args.out) / SWEEPS
    full = str(write_frame(summary, directory / f"{study.name}-summary.csv"))
    print(f"study {study.name}: {len(frame)} episodes ({(frame['status'] != 'done').sum()} did not finish)\n")
    print(terminal_table(summary_view(summary), full=full))
    print(f"\nwrote {directory / study.name}.parquet")
    return 0


def _assignment(flag: str, text: str, parse) -> tuple[str, object]:
    """``PATH=VALUE`` of ``--grid``/``--random``, the value parsed by ``parse``."""
    from ..problems.experiments.study import StudyError

    path, sep, value = text.partition("=")
    if not sep or not path.strip():
        raise StudyError(f"{flag} {text!r}: expected PATH=VALUES, e.g. eps=1e-3,1e-2")
    try:
        return path.strip(), parse(value)
    except ValueError as error:
        raise StudyError(f"{flag} {text!r}: {error}") from None


def _grid_values(text: str) -> list:
    """``1e-3,1e-2`` or a JSON list (``[[0.1, 0.2], [0.0, 0.3]]`` for whole arrays)."""
    if text.strip().startswith("["):
        values = json.loads(text)
        if not isinstance(values, list):
            raise ValueError("expected a JSON list")
        return values
    return [float(value) for value in text.split(",") if value.strip()]


def _distribution(text: str) -> dict[str, list]:
    """``uniform:-0.2,0.0`` (``KIND:A,B``; ``choice:v1,v2,...``)."""
    kind, sep, values = text.partition(":")
    if not sep:
        raise ValueError("expected KIND:A,B, e.g. uniform:-0.2,0.0")
    return {kind.strip(): [float(value) for value in values.split(",") if value.strip()]}


def add_parsers(sub: argparse._SubParsersAction) -> None:
    """Register ``sweep``."""
    p = add_command(
        sub, "sweep", "closed-loop episodes over a grid or random samples of scenario parameters", EXAMPLE, cmd_sweep
    )
    p.add_argument("study", nargs="?", help="study file (TOML; see studies/); the flags below amend or replace it")
    p.add_argument("--name", help="study name (default: the file's stem, or 'sweep')")
    p.add_argument("--scenario", action="append", help="scenario (repeat)")
    p.add_argument("--solver", action="append", help="solver in the loop, 'network' for the chapter's network (repeat)")
    p.add_argument("--grid", action="append", metavar="PATH=V1,V2", help="grid over a scenario parameter (repeat)")
    p.add_argument("--random", action="append", metavar="PATH=KIND:A,B", help="random parameter (repeat)")
    p.add_argument("--count", type=positive_int, help="random draws per grid point")
    p.add_argument("--seed", type=int, help="seed of the random draws")
    p.add_argument("--duration", type=positive_float, help="simulated time of each episode (s)")
    p.add_argument("--claim", action="append", metavar="KEY", help="book claim judged on every episode (repeat)")
    p.add_argument("--criterion", action="append", metavar="'METRIC OP X'", help="criterion judged likewise (repeat)")
    p.add_argument("--reference", help="solver alongside every tick, for the gap to the exact optimum")
    p.add_argument("--profile", choices=("low", "mid", "high"), help="accuracy profile of the solvers (default: mid)")
    p.add_argument(
        "--max-episodes",
        type=positive_int,
        default=MAX_EPISODES,
        metavar="N",
        help=f"refuse a study of more than N episodes (default {MAX_EPISODES:,})",
    )
    p.add_argument(
        "--out", type=writable_dir, default="results/studies", help="output directory (sweeps/NAME.*; resumed)"
    )
    p.add_argument(
        "--batch",
        type=positive_int,
        default=1,
        metavar="N",
        help="advance up to N episodes of one scenario and solver together (the same rows, faster; a batched "
        "episode's wall_time_s is its share of the batch's; 1: each alone)",
    )
    add_cluster_options(
        p, what="run the episodes", serial="one after the other in a worker process (default: one worker per core)"
    )
    p.add_argument(
        "--in-process",
        action="store_true",
        help="run the episodes one after the other in this process (no protection against a solver that hangs "
        "or ends its process)",
    )
