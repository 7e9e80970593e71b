"""``qpbench report DIR...``: the report of what the experiments wrote; nothing is solved or simulated here.

Each directory may hold any of these artefacts (later directories override earlier ones):

- ``results.parquet`` or the journal ``results.jsonl``: ``qpbench run --out DIR``;
- ``claims.csv`` and the closed loops it ran in ``loops/``: ``qpbench claims --out DIR``;
- ``SCENARIO-SOLVER.parquet`` and ``-metrics.json``: ``qpbench simulate --out DIR``;
- ``rnn-verdicts.parquet`` and ``rnn-curves.parquet``: ``qpbench verify-rnn --out DIR``;
- ``errata-demos.csv``: ``qpbench errata --demo all --out DIR``;
- ``bench-*.csv``: ``qpbench bench rnn --out DIR``;
- ``sweeps/NAME.parquet`` and ``NAME.json``: ``qpbench sweep STUDY --out DIR``;
- ``gallery/`` (the executed notebooks as HTML, copied beside the report): ``qpbench gallery --out DIR``.

A section whose artefact is missing says which command writes it. The summary comes first:
correct answers per solver and per chapter (colour-coded), then one line per experiment.
"""

from __future__ import annotations

import inspect
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
from qpbenchmark.shgeom import shgeom

from qpbench.bench.networks import BENCH_FILES
from qpbench.exceptions import QPBenchError, ResultsError
from qpbench.problems.book import CHAPTERS
from qpbench.problems.experiments.errata import ERRATA
from qpbench.problems.experiments.loops import LoopRun, read_loops
from qpbench.problems.experiments.study import Study
from qpbench.problems.experiments.sweep import SWEEPS, read_sweep, summarize_sweep, summary_view
from qpbench.results import JOURNAL, PARQUET, load_results
from qpbench.rnn.verification import summarize_verdicts
from qpbench.summary import OUTCOMES, RESIDUALS, SHIFT, SUMMARY_EXPLAINED, classify_answers, flagged, summarize
from qpbench.timing import (
    compare_runs,
    environment_differences,
    incorrect_answers,
    performance_profiles,
    shared_means,
    size_exponents,
)
from qpbench.tolerances import PROFILES

from .document import Figure, Formula, Section, Table, Text, render_markdown, write_report
from .figures import (
    plot_closed_loop,
    plot_convergence,
    plot_performance_profiles,
    plot_time_against_size,
    plot_time_distributions,
    render_formula,
)
from .gallery import GALLERY, MANIFEST, Gallery, copy_gallery, gallery_blocks, read_gallery
from .scaling_figures import kkt_rate, plot_scaling
from .schemas import check_frame
from .standard_problems import standard_problems_section
from .sweep_figures import plot_sweep

#: Profile of the summary and of the time distributions.
SUMMARY_PROFILE = "mid"
#: Columns of the claims table as shown.
CLAIM_COLUMNS = ["claim", "section", "quantity", "book", "measured", "verdict", "reason"]


@dataclass
class Artefacts:
    """What the experiments wrote into the report's directories (``None``: not there)."""

    results: pd.DataFrame | None = None
    environment: dict = field(default_factory=dict)
    claims: pd.DataFrame | None = None
    loops: dict[tuple[str, str], LoopRun] = field(default_factory=dict)
    verdicts: pd.DataFrame | None = None
    curves: pd.DataFrame | None = None
    errata: pd.DataFrame | None = None
    bench: dict[str, pd.DataFrame] = field(default_factory=dict)
    sweeps: dict[str, tuple[Study, pd.DataFrame]] = field(default_factory=dict)
    gallery: Gallery | None = None
    left_out: list[str] = field(default_factory=list)  # damaged artefacts, each with what is wrong
    runs: list[tuple[str, pd.DataFrame]] = field(default_factory=list)  # each directory's results, in order


def read_artefacts(directories: Sequence[str | Path]) -> Artefacts:
    """Read every artefact of ``directories``; a damaged one (unreadable, or failing its schema:
    :mod:`~qpbench.reports.schemas`) is left out and named in ``found.left_out``.

    Raises
    ------
    ResultsError
        If a directory does not exist or holds none of the artefacts.
    """
    found = Artefacts()
    frames: list[pd.DataFrame] = []
    for directory in map(Path, directories):
        if not directory.is_dir():
            raise ResultsError(f"{directory}: no such run directory (write one with `qpbench run --out DIR`)")
        before = _count(found) + len(frames) + len(found.left_out)
        if (directory / PARQUET).is_file() or (directory / JOURNAL).is_file():
            results = _checked(found, directory, "results", load_results)
            if results is not None:
                frames.append(results)
                found.runs.append((directory.as_posix(), results))
                found.environment = found.environment or results.attrs.get("environment", {})
        for where in (directory, directory / "loops"):
            for run in read_loops(where, found.left_out):  # a damaged run is left out there, named
                found.loops[run.scenario.name, run.solver] = run
        found.claims = _read(found, directory / "claims.csv", pd.read_csv, found.claims)
        found.verdicts = _read(found, directory / "rnn-verdicts.parquet", pd.read_parquet, found.verdicts)
        found.curves = _read(found, directory / "rnn-curves.parquet", pd.read_parquet, found.curves)
        found.errata = _read(found, directory / "errata-demos.csv", pd.read_csv, found.errata)
        for key, (_, name) in BENCH_FILES.items():
            if (table := _read(found, directory / name, pd.read_csv, None)) is not None:
                found.bench[key] = table
        for path in _listing(found, directory / SWEEPS, "*.parquet"):
            if (sweep := _checked(found, path, "sweep", read_sweep)) is not None:
                found.sweeps[sweep[0].name] = sweep
        if (directory / GALLERY / MANIFEST).is_file():
            found.gallery = _checked(found, directory / GALLERY, "gallery", read_gallery) or found.gallery
        if _count(found) + len(frames) + len(found.left_out) == before:
            raise ResultsError(f"{directory}: no results file ({PARQUET} or {JOURNAL}) and no other qpbench artefact")
    if frames:
        frame = pd.concat(frames, ignore_index=True)
        found.results = frame.drop_duplicates(["problem", "solver", "profile"], keep="last").reset_index(drop=True)
    return found


def _read(found: Artefacts, path: Path, reader, current):
    """The table at ``path`` (``current`` if there is none, or it is damaged: then left out)."""
    if not path.is_file():
        return current
    table = _checked(found, path, path.stem, reader)
    return current if table is None else table


def _checked(found: Artefacts, path: Path, artefact: str, reader):
    """``reader(path)`` if it reads and its table passes the artefact's schema; else None, and the
    path with what is wrong goes to ``found.left_out``."""
    try:
        value = reader(path)
    except (OSError, ValueError, KeyError, TypeError, OverflowError, QPBenchError) as error:
        known = isinstance(error, QPBenchError)  # its message names the path already
        found.left_out.append(str(error) if known else f"{path}: unreadable ({type(error).__name__}: {error})")
        return None
    table = value[1] if artefact == "sweep" else value
    problem = check_frame(table, artefact) if isinstance(table, pd.DataFrame) else ""
    if problem:
        found.left_out.append(f"{path}: {problem}")
        return None
    return value


def _listing(found: Artefacts, directory: Path, pattern: str) -> list[Path]:
    """The files ``pattern`` in ``directory`` (none if it is missing; unreadable: left out)."""
    try:
        return sorted(directory.glob(pattern)) if directory.is_dir() else []
    except OSError as error:
        found.left_out.append(f"{directory}: unreadable ({type(error).__name__}: {error})")
        return []


def _count(found: Artefacts) -> int:
    tables = (found.claims, found.verdicts, found.curves, found.errata, found.gallery)
    return len(found.loops) + len(found.bench) + len(found.sweeps) + sum(x is not None for x in tables)


def build_report(directories: Sequence[str | Path], out_dir: str | Path) -> tuple[Path, Path, list[str]]:
    """Write ``index.html`` and ``report.md`` to ``out_dir`` from the artefacts; return their paths
    and what was left out: each damaged artefact (:func:`read_artefacts`), and each section that
    could not be drawn from what was read, with why (the section then says so; the others render)."""
    found = read_artefacts(directories)
    builders: list[tuple[Callable[[Any], Section], Any]] = [
        (summary_section, found),
        (environment_section, found),
        (suite_section, found.results),
        (success_section, found.results),
        (timing_section, found.results),
        (incorrect_section, found.results),
        (standard_problems_section, found.results),
        (sgm_section, found.results),
        (times_section, found.results),
        (rnn_convergence_section, found.curves),
        (rnn_verdicts_section, found.verdicts),
        (closed_loops_section, found.loops),
        (claims_section, found.claims),
        (studies_section, found.sweeps),
        (bench_section, found.bench),
        (errata_section, found.errata),
        (notebooks_section, found.gallery),
        (comparison_section, found.runs),
    ]
    drawn = [_drawn(build, artefact, found.left_out) for build, artefact in builders]
    sections = leave_out_empty([section for section in drawn if section.blocks])  # no blocks: nothing to say
    if found.left_out:
        left_out = pd.DataFrame({"left out of this report": found.left_out})
        sections.insert(1, Section("Left out", [Table(left_out, "damaged artefacts and what is wrong with each")]))
    index, markdown = write_report("qpbench report", sections, out_dir)
    if found.gallery is not None:
        copy_gallery(found.gallery, Path(out_dir))
    findings = Path(out_dir) / FINDINGS_FILE
    findings.write_text(render_findings(directories, sections), encoding="utf-8")
    return index, markdown, found.left_out


#: The page of what the checks found, written beside the report (``docs/findings.md`` is one).
FINDINGS_FILE = "findings.md"

#: The report's sections that say what the checks found (the rest describe the run).
FINDINGS = ("Left out", "Summary", "RNN verdicts", "Claims", "Errata", "Studies", "Benchmarks")


def render_findings(directories: Sequence[str | Path], sections: list[Section]) -> str:
    """What the checks found, as one Markdown page of text and tables: the report's sections
    :data:`FINDINGS` of the artefacts in ``directories``, without figures."""
    read = ", ".join(f"`{Path(d).as_posix()}`" for d in directories)
    note = Text(
        f"Generated by `qpbench report` from the artefacts in {read}: every number below is one of "
        "theirs. The report (`index.html`, `report.md`) has these sections with their figures, and "
        "the run's suite, timings and environment."
    )
    chosen = [Section("About this page", [note]), *(section for section in sections if section.title in FINDINGS)]
    page = render_markdown("What the checks found", chosen, None)
    here = {section.anchor for section in chosen}
    # a link to a section of the report that this page leaves out keeps its words
    return re.sub(r"\[([^\]]+)\]\(#([^)]+)\)", lambda m: m.group(0) if m.group(2) in here else m.group(1), page)


def _drawn(build: Callable[[Any], Section], artefact: Any, left_out: list[str]) -> Section:
    """``build(artefact)``, or, where the artefact passed its schema and still cannot be drawn, a
    section that says so (and the reason in ``left_out``): one artefact never ends the report."""
    try:
        return build(artefact)
    except Exception as error:  # noqa: BLE001 - a section of the report, not the report
        title = build.__name__.removesuffix("_section").replace("_", " ").capitalize()
        left_out.append(f"section {title!r}: cannot be drawn from these artefacts ({type(error).__name__}: {error})")
        return Section(title, [Text(f"Cannot be drawn from these artefacts ({type(error).__name__}: {error}).")])


@dataclass(frozen=True)
class Missing(Text):
    """What a section would show that the artefacts read do not hold: the command that writes it.
    A section of nothing else is left out of the report, and named in the summary's line."""

    command: str = ""


def _missing(command: str) -> Missing:
    return Missing(f"Not in these results: `{command}` writes it (then `qpbench report DIR` again).", command)


def leave_out_empty(sections: list[Section]) -> list[Section]:
    """``sections`` without those that hold nothing but :class:`Missing` blocks, one line in the first
    section (the summary) naming each left out and the command that writes it."""
    empty = [s for s in sections if s.blocks and all(isinstance(b, Missing) for b in s.blocks)]
    kept = [s for s in sections if s not in empty]
    if empty and kept:
        named = "; ".join(f"{s.title} (`{s.blocks[0].command}`)" for s in empty)
        kept[0] = Section(kept[0].title, [*kept[0].blocks, Text(f"Left out, not in these results: {named}.")])
    return kept


def profile_order(profiles) -> list[str]:
    """Profiles from the least to the most accurate (``low``, ``mid``, ``high``, then the absolute forms)."""
    base = list(PROFILES)
    return sorted(
        profiles,
        key=lambda p: (
            p.endswith("-absolute"),
            base.index(p.split("-")[0]) if p.split("-")[0] in base else len(base),
            p,
        ),
    )


def summary_section(found: Artefacts) -> Section:
    """Correct answers per solver and per chapter at the summary profile, and one line per experiment."""
    blocks: list = []
    frame = found.results
    if frame is not None:
        profile = SUMMARY_PROFILE if SUMMARY_PROFILE in set(frame["profile"]) else profile_order(frame["profile"])[0]
        rows = summarize(frame)
        rows = rows[rows["profile"] == profile]
        table = rows[["solver", "problems", *OUTCOMES, "success_%"]].reset_index(drop=True)
        shade = pd.DataFrame(float("nan"), index=table.index, columns=table.columns)
        shade["success_%"] = table["success_%"] / 100
        blocks += [
            Text(
                f"Answers at the {profile} profile ([how they are counted](#success-rate-per-solver-and-profile); "
                "[every answer that is not correct](#answers-not-correct), with its reason; "
                "[timing](#timing)):"
            ),
            Table(table, "correct / wrong / no answer / unsupported per solver", shade),
        ]
        by_chapter, shade = _correct_per_chapter(
            frame[frame["profile"] == profile].assign(outcome=lambda f: classify_answers(f))
        )
        blocks.append(Table(by_chapter, "correct answers / problems the solver applies to, per chapter", shade))
        feasible_not_unique = frame["reference_certified"].astype(bool) & ~frame["unique_optimum"].astype(bool)
        not_unique = frame.loc[feasible_not_unique, "problem"].nunique()
        if not_unique:
            blocks.append(
                Text(
                    f"{not_unique} feasible problems have no unique optimum (or an ill-conditioned one): "
                    "answers there are judged by certificate and objective gap, not by distance."
                )
            )
    else:
        blocks.append(_missing("qpbench run --out DIR"))
    lines = []
    if found.claims is not None:
        counts = found.claims["verdict"].value_counts()
        lines.append(f"[Claims](#claims): {', '.join(f'{n} {v}' for v, n in counts.items())} (of {len(found.claims)}).")
    if found.verdicts is not None and not found.verdicts.empty:
        summary = summarize_verdicts(found.verdicts)
        reached = int((summary["at_optimum"] == summary["problems"]).sum())
        lines.append(
            f"[Networks](#rnn-verdicts): {reached} of {len(summary)} (chapter, network) pairs reach the "
            "reference optimum on every feasible problem."
        )
    if found.loops:
        lines.append(f"[Closed loops](#closed-loops): {len(found.loops)} runs read.")
    if found.sweeps:
        episodes = sum(len(frame) for _, frame in found.sweeps.values())
        lines.append(f"[Studies](#studies): {len(found.sweeps)} studies, {episodes} closed-loop episodes.")
    lines.append(f"[Errata](#errata): {len(ERRATA)} equations used in another form than printed.")
    blocks += [Text(line) for line in lines]
    return Section("Summary", blocks)


def _correct_per_chapter(rows: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """``correct/applicable`` per solver (rows) and chapter (columns), and the shares for the colours."""
    applicable = rows[rows["outcome"] != "unsupported"]
    chapters = sorted(int(c) for c in rows["chapter"].dropna().unique())
    table, shade = [], []
    for solver, group in applicable.groupby("solver", sort=True):
        cells, shares = {"solver": solver}, {"solver": float("nan")}
        for chapter in chapters:
            in_chapter = group[group["chapter"] == chapter]
            correct = int((in_chapter["outcome"] == "correct").sum())
            cells[f"ch{chapter}"] = f"{correct}/{len(in_chapter)}" if len(in_chapter) else "-"
            shares[f"ch{chapter}"] = correct / len(in_chapter) if len(in_chapter) else float("nan")
        table.append(cells)
        shade.append(shares)
    return pd.DataFrame(table), pd.DataFrame(shade)


def environment_section(found: Artefacts) -> Section:
    """Machine, packages, commit, and what the results hold."""
    environment, frame = found.environment, found.results
    packages = pd.DataFrame([{"package": k, "version": v} for k, v in environment.get("packages", {}).items() if v])
    blocks: list = [
        Text(
            f"Machine: {environment.get('cpu', '?')} ({environment.get('cores', '?')} cores), "
            f"{environment.get('platform', '?')}; Python {environment.get('python', '?')}; qpbench commit "
            f"{environment.get('commit', '?')}; run on {environment.get('date', '?')}."
        )
    ]
    if frame is not None:
        blocks.append(
            Text(
                f"Results: {frame['problem'].nunique()} problems x {frame['solver'].nunique()} solvers x "
                f"{frame['profile'].nunique()} profiles = {len(frame)} answers."
            )
        )
    blocks.append(Table(packages, "package versions"))
    return Section("Environment", blocks)


def suite_section(frame: pd.DataFrame | None) -> Section:
    """Each chapter's formulation (its builder's math, with the book's equations) and its problems:
    the chapters these results hold (every chapter, without results)."""
    blocks: list = [
        Text(
            "Every problem is one control tick's QP `min 1/2 x'Px + q'x s.t. Gx <= h, Ax = b, lb <= x <= ub` "
            "built from Pinocchio kinematics; `qpbench show PROBLEM` prints one."
        )
    ]
    problems = frame.drop_duplicates("problem") if frame is not None else None
    held = set(problems["chapter"]) if problems is not None else {chapter.number for chapter in CHAPTERS}
    rows = []
    for chapter in (chapter for chapter in CHAPTERS if chapter.number in held):
        module = sys.modules[chapter.builder.__module__]
        blocks.append(Text(f"Chapter {chapter.number}, {chapter.title}; book equations {' '.join(module.EQUATIONS)}:"))
        blocks += [Formula(line, render_formula(line)) for line in formulation(module.__doc__ or "")]
        if problems is not None:
            in_chapter = problems[problems["chapter"] == chapter.number]
            random = in_chapter["problem"].str.contains("random")
            rows.append(
                {
                    "chapter": chapter.number,
                    "problems": len(in_chapter),
                    "harvested": int((~random).sum()),
                    "seeded random": int(random.sum()),
                    **{
                        label: ", ".join(str(v) for v in sorted(in_chapter[column].unique()))
                        for label, column in (("n", "n"), ("eq rows", "n_eq"), ("ineq rows", "n_ineq"))
                    },
                }
            )
    if rows:
        blocks.insert(1, Table(pd.DataFrame(rows), "problems per chapter in these results"))
    others = sorted(held - {chapter.number for chapter in CHAPTERS}, key=str)
    if others:
        blocks.append(
            Text(f"Problems of no chapter of the book (their `chapter` field): {', '.join(map(str, others))}.")
        )
    return Section("Suite", blocks)


def formulation(docstring: str) -> list[str]:
    """The ``.. math::`` lines of a builder module's docstring, one constraint per line (split at ``,\\;``)."""
    doc = inspect.cleandoc(docstring)
    lines = []
    for block in re.findall(r"\.\. math::\n\n((?:    .*\n?|\n)+)", doc + "\n"):
        tex = " ".join(line.strip() for line in block.splitlines() if line.strip())
        lines += [part.strip() for part in tex.split(r",\;") if part.strip()]
    return lines


def success_section(frame: pd.DataFrame | None) -> Section:
    """Success per solver (rows) and profile (columns), what each answer counted as, and the answers flagged."""
    title = "Success rate per solver and profile"
    if frame is None:
        return Section(title, [_missing("qpbench run --out DIR")])
    not_certified = flagged(frame)
    summary = summarize(frame)
    order = profile_order(summary["profile"].unique())
    success = summary.pivot(index="solver", columns="profile", values="success_%")[order]
    success = success.rename_axis(columns=None).reset_index()
    shade = pd.DataFrame(float("nan"), index=success.index, columns=success.columns)
    shade[order] = success[order] / 100
    outcomes = summary[["solver", "profile", "problems", *OUTCOMES]].copy()
    outcomes["profile"] = pd.Categorical(outcomes["profile"], order, ordered=True)
    return Section(
        title,
        [
            Text(SUMMARY_EXPLAINED),
            Table(success, "success_%: correct answers over the problems each solver applies to", shade),
            Table(
                outcomes.sort_values(["profile", "solver"]).astype({"profile": str}),
                "correct / wrong / no answer / unsupported, per profile",
            ),
            Table(not_certified.head(40), "solved but not certified (first 40)")
            if not_certified.size
            else Text("No answer called solved fails its certificate."),
        ],
    )


#: How to read the timing section.
TIMING_EXPLAINED = (
    "Two means of wall time, over different problems. gm_time_shared: the geometric mean over the "
    "problems every compared solver answered correctly (shared_problems; compared: a solver that applies "
    "to every problem of the run, so not a chapter's own network), relative to the fastest: a ratio of "
    "speeds. sgm_time_qpbenchmark: qpbenchmark's shifted geometric mean (shift 10 s) over the problems "
    "the solver applies to, each answer that is not correct charged the time limit (10 s), relative to "
    "the best: with sub-millisecond solves it counts failures far more than it measures speed. The "
    "performance profiles (Dolan and More) draw both at once: the fraction of its problems each solver "
    "answered correctly within a factor tau of the fastest correct answer; a problem it did not answer "
    "correctly is never reached, so a curve ends at its success rate."
)


def timing_section(frame: pd.DataFrame | None) -> Section:
    """Means of wall time over shared problems beside qpbenchmark's, and performance profiles per profile."""
    title = "Timing"
    if frame is None:
        return Section(title, [_missing("qpbench run --out DIR")])
    order = profile_order(frame["profile"].unique())
    summary = summarize(frame)[["solver", "profile", "success_%", "median_time_us", "sgm_time"]]
    table = shared_means(frame).merge(summary, on=["solver", "profile"])
    table = table.rename(columns={"sgm_time": "sgm_time_qpbenchmark"})
    table["profile"] = pd.Categorical(table["profile"], order, ordered=True)
    table = table.sort_values(["profile", "gm_time_shared", "solver"], na_position="last").astype({"profile": str})
    blocks: list = [
        Text(TIMING_EXPLAINED),
        Table(
            table.reset_index(drop=True),
            "wall-time means per solver and profile (sort by a column's head)",
            sortable=True,
        ),  # fmt: skip
    ]
    for profile in order:
        blocks.append(
            Figure(
                f"performance-{profile}.png",
                plot_performance_profiles(performance_profiles(frame, profile), f"{profile} profile"),
                f"performance profiles, {profile} profile: fraction of the problems each solver applies to that it "
                "answered correctly within tau times the fastest correct answer",
            )
        )
        counted = performance_profiles(frame, profile, "iterations")
        if len(counted) > 1:
            blocks.append(
                Figure(
                    f"performance-iterations-{profile}.png",
                    plot_performance_profiles(counted, f"{profile} profile, iterations"),
                    f"performance profiles in iterations, {profile} profile, of the solvers that report them (an "
                    "iteration is not the same work across algorithm families: an ADMM step, an interior-point "
                    "step, a network's Euler step)",
                )
            )
    profile = SUMMARY_PROFILE if SUMMARY_PROFILE in order else order[0]
    exponents = size_exponents(frame, profile)
    answered = frame[(frame["profile"] == profile) & (classify_answers(frame) == "correct")]
    blocks += [
        Table(
            exponents,
            f"growth of wall time with problem size, {profile} profile: t ~ size^exponent "
            "(least squares over each solver's correct answers)",
            sortable=True,
        ),  # fmt: skip
        Figure(
            f"time-size-{profile}.png",
            plot_time_against_size(answered, exponents, f"{profile} profile, correct answers"),
            f"wall time against problem size (variables + rows), {profile} profile, with each solver's exponent",
        ),
    ]
    return Section(title, blocks)


def incorrect_section(frame: pd.DataFrame | None) -> Section:
    """Every answer that is not correct (wrong, unresolved or no answer), with why; one anchor per problem."""
    title = "Answers not correct"
    if frame is None:
        return Section(title, [_missing("qpbench run --out DIR")])
    table = incorrect_answers(frame)
    if table.empty:
        return Section(title, [Text("Every answer of these results is correct or outside its solver's class.")])
    counts = table["outcome"].value_counts()
    return Section(
        title,
        [
            Text(
                f"{counts.get('wrong', 0)} wrong answers, {_unresolved(counts)}{counts.get('no_answer', 0)} without "
                "an answer, each with its reason (the failed certificate fields, those rounding leaves undecided, "
                "or the solver's). The first row of each "
                "problem is its anchor (`#problem-ID`); sort by a column's head."
            ),
            Table(table, "answers that are not correct", sortable=True, anchors="problem"),
        ],
    )


def _unresolved(counts: pd.Series) -> str:
    """``"N unresolved at this tolerance, "`` where there are any."""
    n = int(counts.get("unresolved", 0))
    return f"{n} unresolved at this tolerance (rounding decides them), " if n else ""


def sgm_section(frame: pd.DataFrame | None) -> Section:
    """qpbenchmark's shifted geometric means (shift 10) of wall time and of the residuals."""
    title = "Shifted geometric means"
    if frame is None:
        return Section(title, [_missing("qpbench run --out DIR")])
    summary = summarize(frame)[["solver", "profile", "sgm_time", "median_time_us"]]
    rows = []
    for (solver, profile), group in frame[frame["status"] == "solved"].groupby(["solver", "profile"]):
        rows.append(
            {
                "solver": solver,
                "profile": profile,
                **{
                    f"sgm_{name}": shgeom(group[name].dropna().to_numpy(dtype=float), SHIFT)
                    for name in RESIDUALS
                    if name in group and group[name].notna().any()
                },
            }
        )
    merged = summary.merge(pd.DataFrame(rows), on=["solver", "profile"], how="left")
    merged["profile"] = pd.Categorical(merged["profile"], profile_order(merged["profile"].unique()), ordered=True)
    return Section(
        title,
        [
            Text(
                f"Time: shifted geometric mean (shift {SHIFT:g} s, the time limit for answers not certified), "
                "relative to the best solver of the profile, as qpbenchmark; median_time_us gives the absolute "
                "scale. Residuals: shifted geometric mean (shift 10) over the answers each solver called solved."
            ),
            Table(merged.sort_values(["profile", "sgm_time"]).astype({"profile": str})),
        ],
    )


def times_section(frame: pd.DataFrame | None) -> Section:
    """The wall-time distribution of certified answers, per chapter."""
    title = "Time distributions per chapter"
    if frame is None or SUMMARY_PROFILE not in set(frame["profile"]):
        return Section(title, [_missing(f"qpbench run --profile {SUMMARY_PROFILE} --out DIR")])
    figure = Figure(
        "times.png",
        plot_time_distributions(frame, SUMMARY_PROFILE),
        f"wall time of certified answers, {SUMMARY_PROFILE} profile (shared axis, microseconds)",
    )
    return Section(title, [figure])


def rnn_convergence_section(curves: pd.DataFrame | None) -> Section:
    """One figure per chapter: the curves networks' natural residual and distance to the optimum."""
    title = "RNN convergence"
    if curves is None:
        return Section(title, [_missing("qpbench verify-rnn --out DIR")])
    blocks: list = [
        Text(
            "Each network integrated cold (explicit Euler, stable step) at the high profile; curves "
            "show the natural residual and the distance to the reference optimum against RNN time in "
            "units of eps. Line styles differ so that curves drawn over each other stay visible."
        )
    ]
    for (chapter, problem), group in curves.groupby(["chapter", "problem"], sort=True):
        histories = {
            variant: rows[["time_eps", "natural_residual", "distance"]].to_numpy()
            for variant, rows in group.groupby("variant", sort=False)
        }
        blocks.append(
            Figure(f"rnn-ch{chapter}.png", plot_convergence(histories, problem), f"chapter {chapter}: {problem}")
        )
    return Section(title, blocks)


def rnn_verdicts_section(verdicts: pd.DataFrame | None) -> Section:
    """The verdict of each network per chapter, from ``qpbench verify-rnn``'s rows."""
    title = "RNN verdicts"
    if verdicts is None:
        return Section(title, [_missing("qpbench verify-rnn --out DIR")])
    summary = summarize_verdicts(verdicts)
    shade = pd.DataFrame(float("nan"), index=summary.index, columns=summary.columns)
    if not summary.empty:
        shade["at_optimum"] = summary["at_optimum"] / summary["problems"]
    return Section(
        title,
        [
            Text(
                "Verdict of each network per chapter (Euler, high profile) on the feasible problems; "
                "`qpbench verify-rnn` for the per-problem rows."
            ),
            Table(summary, "at_optimum: problems on which the network reaches the reference optimum", shade),
        ],
    )


def closed_loops_section(loops: dict[tuple[str, str], LoopRun]) -> Section:
    """Each chapter's report loop (the runs found for it), drawn as the book's figures."""
    title = "Closed loops"
    if not loops:
        return Section(title, [_missing("qpbench claims --out DIR")])
    blocks: list = []
    for chapter in CHAPTERS:
        runs = [run for (name, _), run in sorted(loops.items()) if name == chapter.report_loop]
        if not runs:
            blocks.append(_missing(f"qpbench simulate {chapter.report_loop} --out DIR"))
        for run in runs:
            trajectory, scenario = run.trajectory, run.scenario
            blocks.append(
                Figure(
                    f"{scenario.name}-{re.sub(r'[^A-Za-z0-9._-]', '_', run.solver)}.png",
                    plot_closed_loop(trajectory, scenario, run.solver),
                    f"{scenario.name}: book Sect. {scenario.section}, {scenario.duration:g} s with {run.solver} in the "
                    f"loop ({trajectory.failures} failed ticks, marked in red)",
                )
            )
    return Section(title, blocks)


def claims_section(claims: pd.DataFrame | None) -> Section:
    """The book's numeric claims: book value, measured value, verdict and reason."""
    if claims is None:
        return Section("Claims", [_missing("qpbench claims --out DIR")])
    return Section(
        "Claims",
        [
            Text(
                "Every numeric claim of the book's numerical sections, with a solver in the loop; a claim not "
                "reproduced is reported with the measurement and the reason."
            ),
            Table(claims[[c for c in CLAIM_COLUMNS if c in claims]].astype(object).fillna("")),
        ],
    )


def errata_section(demos: pd.DataFrame | None) -> Section:
    """The errata ledger, with the demonstrations' measurements where ``qpbench errata --demo`` wrote them."""
    rows = pd.DataFrame(
        [
            {
                "key": e.key,
                "equations": e.equations,
                "as printed": e.printed,
                "as used": e.used,
                "why": e.why,
                "printed form": e.outcome,
            }
            for e in ERRATA
        ]
    )
    blocks: list = [Text("The equations qpbench uses in another form than the book prints, and why.")]
    if demos is not None and {"key", "as printed", "as used"} <= set(demos.columns):
        measured = demos.set_index(demos["key"].astype(str))
        rows["printed, measured"] = rows["key"].map(measured["as printed"])
        rows["used, measured"] = rows["key"].map(measured["as used"])
        blocks.append(
            Text(
                "Measured columns: each row's demonstration, the printed form beside the used one "
                "(`qpbench errata --demo KEY`)."
            )
        )
    else:
        blocks.append(_missing("qpbench errata --demo all --fast --out DIR"))
    blocks.append(Table(rows.fillna("")))
    return Section("Errata", blocks)


def notebooks_section(gallery: Gallery | None) -> Section:
    """The chapter notebooks as they ran: a link to each page of the gallery beside the report."""
    if gallery is None:
        return Section("Notebooks", [_missing("qpbench gallery --out DIR")])
    return Section("Notebooks", gallery_blocks(gallery))


def comparison_section(runs: list[tuple[str, pd.DataFrame]]) -> Section:
    """Each later run's times over the first's, per solver and profile, on the problems both answered
    correctly, and what differs between their machines and versions; nothing for one run."""
    title = "Comparing runs"
    if len(runs) < 2:
        return Section(title, [])
    first, base = runs[0]
    blocks: list[Text | Table] = [
        Text(
            f"Ratios of wall time to the first run, `{first}`, over the problems both runs answered correctly "
            "(below 1: faster). The other sections read the runs together, a later run's answer replacing an "
            "earlier one's for the same problem, solver and profile."
        )
    ]
    for label, frame in runs[1:]:
        table = compare_runs(base, frame)
        differences = environment_differences(base.attrs.get("environment", {}), frame.attrs.get("environment", {}))
        said = "; ".join(differences) if differences else "the same CPU, commit and package versions"
        blocks += [
            Text(f"`{label}` against `{first}`: {said}."),
            Table(table, f"time ratio {label} / {first}, per solver and profile", sortable=True),
        ]
    return Section(title, blocks)


def studies_section(sweeps: dict[str, tuple[Study, pd.DataFrame]]) -> Section:
    """Each study: what it asks, one row per scenario and solver (successes with a 95 % interval,
    for a one-parameter grid the largest value up to which every episode succeeds), its figure."""
    if not sweeps:
        return Section("Studies", [_missing("qpbench sweep studies/ch4_monte_carlo.toml --out DIR")])
    blocks: list = [
        Text(
            "Closed-loop episodes over a grid or random draws of scenario parameters (`qpbench sweep`). An "
            "episode succeeds when every claim and criterion of its study holds (no failed tick when it has none)."
        )
    ]
    for name, (study, frame) in sweeps.items():
        unfinished = int((frame["status"] != "done").sum())
        judged = ", ".join([*study.claims, *(c.text for c in study.criteria)]) or "no failed tick"
        blocks.append(
            Text(
                f"`{name}`: {study.description or 'a study'}. {len(frame)} episodes"
                f"{f' ({unfinished} did not finish)' if unfinished else ''}; judged by: {judged}."
            )
        )
        summary = summarize_sweep(study, frame)
        view = summary_view(summary)
        shade = pd.DataFrame(float("nan"), index=view.index, columns=view.columns)
        shade["success % [95% CI]"] = summary["success_fraction"]
        blocks.append(Table(view, f"{name}: successes per scenario and solver", shade))
        blocks.append(Figure(f"study-{name}.png", plot_sweep(study, frame), f"{name}: {study.description}"))
    return Section("Studies", blocks)


def bench_section(tables: dict[str, pd.DataFrame]) -> Section:
    """The tables of ``qpbench bench rnn | sweep | scaling`` (every ratio measured in one run on
    one machine), and the scaling times drawn log-log."""
    if not tables:
        return Section("Benchmarks", [_missing("qpbench bench rnn --out DIR")])
    blocks: list = [
        Text(
            "Measured in one run of `qpbench bench rnn` on the machine of that run; ratios are to DAQP in the same run."
        )
    ]
    for key, (title, _) in BENCH_FILES.items():
        if key == "scaling-times" and key in tables:
            times = tables[key]
            caption = (
                f"{title}: log-log, the dashed line is one dense LU of the KKT matrix "
                f"({kkt_rate(times):.1f} GFLOP/s at the largest size on that machine)"
            )
            blocks.append(Figure("bench-scaling.png", plot_scaling(times), caption))
        elif key in tables:
            blocks.append(Table(tables[key], title))
    return Section("Benchmarks", blocks)
