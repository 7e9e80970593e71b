"""`qpbench report`: a self-contained HTML page (valid, every figure embedded) and the same in Markdown."""

from __future__ import annotations

import base64
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

from qpbench.cli import main

VOID = {"meta", "img", "br", "hr", "link", "input"}
PNG = b"\x89PNG\r\n\x1a\n"


class StrictChecker(HTMLParser):
    """Well-formed HTML: every non-void element closed in order; collects img sources and links."""

    def __init__(self) -> None:
        super().__init__()
        self.stack: list[str] = []
        self.images: list[str] = []
        self.links: list[str] = []
        self.errors: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "img":
            self.images.append(attrs.get("src", ""))
        if "href" in attrs:
            self.links.append(attrs["href"])
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1] if self.stack else 'nothing'}")
        else:
            self.stack.pop()


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    """A run, the verdicts and curves of two networks, one claim with its loop, one erratum: then the report."""
    base = tmp_path_factory.mktemp("report")
    run = str(base / "run")
    solvers = ["--solver", "daqp", "--solver", "osqp", "--solver", "rnn-generic"]
    assert main(["run", *solvers, "--profile", "mid", "--repeats", "1", "--in-process", "-q", "--out", run]) == 0
    variants = ["--variant", "rnn-generic", "--variant", "rnn-ch4-printed"]
    assert main(["verify-rnn", *variants, "--no-closed-loop", "-q", "--out", run]) == 0
    assert main(["claims", "--claim", "ch6-fixed-point-torque", "-q", "--out", run]) == 0
    assert main(["simulate", "ch4-single-obstacle", "--duration", "0.5", "-q", "--out", run]) == 0
    assert main(["errata", "--demo", "6.16", "-q", "--out", run]) == 0
    assert main(["report", run, "--out", str(base / "report")]) == 0
    return base / "report"


def test_html_is_well_formed_self_contained_and_embeds_every_figure(report):
    text = (report / "index.html").read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and '<meta charset="utf-8">' in text
    checker = StrictChecker()
    checker.feed(text)
    checker.close()
    assert not checker.errors and checker.stack == []
    figures = sorted((report / "figures").glob("*.png"))
    names = {path.name for path in figures}
    assert {"times.png", "rnn-ch4.png", "ch6-fixed-point-daqp.png", "ch4-single-obstacle-daqp.png"} <= names
    assert len(names) == 9  # times, 6 RNN curves (every chapter has one of the two networks), 2 closed loops
    formulas = text.count('class="formula"')
    assert len(checker.images) == len(figures) + formulas and formulas >= 6  # every chapter's formulation drawn
    for src in checker.images:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]).startswith(PNG)
    assert all(link.startswith("#") for link in checker.links)  # only in-page anchors
    assert not re.search(r"(src|href)=\"(https?:)?//", text)


def test_markdown_has_the_same_sections_and_its_figures_exist(report):
    html_text = (report / "index.html").read_text(encoding="utf-8")
    markdown = (report / "report.md").read_text(encoding="utf-8")
    sections = re.findall(r"<h2>(.*?)</h2>", html_text)
    assert sections == re.findall(r"^## (.*)$", markdown, flags=re.M)
    assert {
        "Environment",
        "Suite",
        "Success rate per solver and profile",
        "Shifted geometric means",
        "Time distributions per chapter",
        "RNN convergence",
        "RNN verdicts",
        "Closed loops",
        "Claims",
        "Errata",
    } <= set(sections)
    for target in re.findall(r"!\[[^]]*\]\(([^)]+)\)", markdown):
        assert (report / target).is_file()


def test_the_findings_page_has_the_reports_findings_without_figures(report):
    findings = (report / "findings.md").read_text(encoding="utf-8")
    markdown = (report / "report.md").read_text(encoding="utf-8")
    sections = re.findall(r"^## (.*)$", findings, flags=re.M)
    assert sections == ["About this page", "Summary", "RNN verdicts", "Claims", "Studies", "Benchmarks", "Errata"]
    assert "![" not in findings and "$$" not in findings  # text and tables only
    claims = markdown.split("## Claims")[1].split("\n## ")[0]
    assert claims in findings  # the report's own section, word for word
    anchors = {re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") for title in sections}
    assert set(re.findall(r"\]\(#([^)]+)\)", findings)) <= anchors  # no link to a section left out


def test_report_reads_the_artefacts_and_says_which_are_missing(report):
    html_text = (report / "index.html").read_text(encoding="utf-8")
    assert html_text.index('id="summary"') < html_text.index('id="environment"')  # the summary comes first
    assert "ch6-fixed-point-torque" in html_text and "reproduced" in html_text  # from claims.csv
    missing = "Not in these results: <code>qpbench simulate ch1-circle-repeatability-corrected --out DIR</code>"
    assert missing in html_text  # a chapter's loop that no experiment wrote
    errata = html_text[html_text.index('id="errata"') :]
    assert "printed, measured" in errata  # from errata-demos.csv
    markdown = (report / "report.md").read_text(encoding="utf-8")
    assert "$$" in markdown  # formulas as LaTeX in the Markdown rendering
    summary = markdown.split("## Summary")[1].split("\n## ")[0]
    assert re.search(r"\| daqp +\| 106 +\| 106 ", summary)  # solver, problems, correct: integers as integers


def test_report_of_a_missing_run_is_one_error_line(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nothing"), "--out", str(tmp_path / "r")]) == 2
    assert "no such run directory" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert main(["report", str(tmp_path / "empty"), "--out", str(tmp_path / "r")]) == 2
    assert "no results file" in capsys.readouterr().err


def test_a_damaged_artefact_is_one_error_line(report, tmp_path, capsys):
    run = report.parent / "run"
    damaged = tmp_path / "damaged"
    shutil.copytree(run, damaged)
    (damaged / "rnn-verdicts.parquet").write_bytes(b"not parquet")
    # Left out and named in one line; the rest of the report renders (exit 1: something was left out).
    assert main(["report", str(damaged), "--out", str(tmp_path / "r")]) == 1
    assert "rnn-verdicts.parquet: unreadable" in capsys.readouterr().err
    assert "## Left out" in (tmp_path / "r" / "report.md").read_text()


def test_a_damaged_closed_loop_file_is_one_error_line(tmp_path, capsys):
    (tmp_path / "x-daqp-metrics.json").write_text("not json")
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "r")]) == 1
    assert "x-daqp-metrics.json: not a closed-loop run of qpbench (JSONDecodeError" in capsys.readouterr().err
    (tmp_path / "x-daqp-metrics.json").write_text('{"scenario": "no-such-scenario", "duration": 1, "solver": "daqp"}')
    (tmp_path / "x-daqp.parquet").write_bytes(b"")
    assert main(["report", str(tmp_path), "--out", str(tmp_path / "r")]) == 1  # left out, named
    assert "not a closed-loop run of qpbench" in capsys.readouterr().err
