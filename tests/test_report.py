"""`qpbench report`: a self-contained HTML page (valid, every figure embedded) and the same in Markdown."""

from __future__ import annotations

import base64
import html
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
    assert {"performance-mid.png", "performance-iterations-mid.png", "time-size-mid.png"} <= names  # timing
    assert len(names) == 12  # times, 3 timing, 6 RNN curves (every chapter has one of the networks), 2 loops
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
        "Timing",
        "Answers not correct",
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
    assert sections == ["About this page", "Summary", "RNN verdicts", "Claims", "Errata"]
    assert "![" not in findings and "$$" not in findings  # text and tables only
    claims = markdown.split("## Claims")[1].split("\n## ")[0]
    assert claims in findings  # the report's own section, word for word
    anchors = {re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") for title in sections}
    assert set(re.findall(r"\]\(#([^)]+)\)", findings)) <= anchors  # no link to a section left out


def test_the_report_holds_only_what_the_run_holds(report):
    html_text = (report / "index.html").read_text(encoding="utf-8")
    sections = re.findall(r"<h2>(.*?)</h2>", html_text)
    assert "Studies" not in sections and "Benchmarks" not in sections  # no sweep, no bench in this run
    summary = html_text[html_text.index('id="summary"') : html_text.index('id="environment"')]
    assert "Left out, not in these results: Studies" in summary and "Benchmarks (<code>qpbench bench rnn" in summary
    for section in re.split(r'<section id="', html_text)[1:]:
        body = re.sub(r"<h2>.*?</h2>", "", section.split("</section>")[0])
        assert re.sub(r"<p>Not in these results:.*?</p>", "", body).strip(), section[:40]  # never only missing
    assert "display: flex; flex-wrap: wrap" in html_text  # the navigation wraps at any width


def test_every_answer_that_is_not_correct_has_its_row_and_its_anchor(report):
    html_text = (report / "index.html").read_text(encoding="utf-8")
    assert '<a href="#answers-not-correct">' in html_text and '<a href="#timing">' in html_text  # from the summary
    table = html_text[html_text.index('id="answers-not-correct"') :].split("</section>")[0]
    assert '<table class="sortable">' in table and "<script>" in html_text
    anchored = re.findall(r'<tr id="problem-([^"]+)">', table)
    assert anchored and len(anchored) == len(set(anchored))  # one anchor per problem
    assert any(name.startswith("ch6-") for name in anchored)  # rnn-generic does not converge on chapter 6
    markdown = (report / "report.md").read_text(encoding="utf-8")
    rows = markdown.split("## Answers not correct")[1].split("\n## ")[0]
    assert "| rnn-generic" in rows and "no_answer" in rows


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


#: Loaded before the page's own scripts: records errors, then measures the page and sorts one table.
PROBE = """<script>
window.qpbenchErrors = [];
window.addEventListener("error", (event) => window.qpbenchErrors.push(String(event.message)));
const consoleError = console.error;
console.error = (...words) => { window.qpbenchErrors.push(words.join(" ")); consoleError(...words); };
window.addEventListener("load", () => {
  const table = document.querySelector("#answers-not-correct table.sortable");
  const head = Array.from(table.tHead.rows[0].cells).find((cell) => cell.textContent === "solver");
  head.click(); head.click();  // descending by solver
  const probe = document.createElement("pre");
  probe.id = "qpbench-probe";
  probe.textContent = JSON.stringify({
    width: window.innerWidth,
    scroll: document.documentElement.scrollWidth,
    errors: window.qpbenchErrors,
    first: table.tBodies[0].rows[0].cells[head.cellIndex].textContent,
  });
  document.body.appendChild(probe);
});
</script>"""


def _browse(page: Path, width: int, tmp_path: Path) -> dict:
    """What headless Chromium finds on ``page`` at ``width`` px (:data:`PROBE`)."""
    import json
    import subprocess

    probed = tmp_path / f"probe-{width}.html"
    probed.write_text(page.read_text(encoding="utf-8").replace("<head>", "<head>" + PROBE, 1), encoding="utf-8")
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", f"--user-data-dir={tmp_path / f'profile-{width}'}",
             f"--window-size={width},900", "--virtual-time-budget=5000", "--dump-dom"]  # fmt: skip
    dom = subprocess.run([browser, *flags, probed.as_uri()], capture_output=True, text=True, timeout=120).stdout
    found = re.search(r'<pre id="qpbench-probe">([^<]*)</pre>', dom)
    assert found, dom[-500:]
    return json.loads(html.unescape(found.group(1)))


@pytest.mark.skipif(not (shutil.which("chromium") or shutil.which("chromium-browser")), reason="no Chromium installed")
@pytest.mark.parametrize("width", [1024, 1400])
def test_the_page_fits_its_window_in_a_real_browser_and_sorts(report, width, tmp_path):
    seen = _browse(report / "index.html", width, tmp_path)
    assert seen["errors"] == []  # no console error, no script error
    assert seen["scroll"] <= seen["width"]  # no horizontal overflow: the navigation wraps, tables scroll
    assert seen["first"] == "rnn-generic"  # two clicks on the head: sorted by solver, descending


def test_a_report_of_two_runs_compares_their_times(tmp_path, default_suite):
    from qpbench.io import save_qp

    suite = tmp_path / "suite"
    for qp in [qp for qp in default_suite if qp.metadata.chapter == 2][:2]:
        save_qp(qp, suite / f"{qp.problem_id}.npz")
    for run in ("a", "b"):
        assert main(["run", "--suite", str(suite), "--solver", "daqp", "--profile", "mid", "--repeats", "1",
                     "--in-process", "-q", "--out", str(tmp_path / run)]) == 0  # fmt: skip
    assert main(["report", str(tmp_path / "a"), str(tmp_path / "b"), "--out", str(tmp_path / "r"), "-q"]) == 0
    markdown = (tmp_path / "r" / "report.md").read_text(encoding="utf-8")
    section = markdown.split("## Comparing runs")[1].split("\n## ")[0]
    assert "the same CPU, commit and package versions" in section
    assert re.search(r"\| daqp +\| mid +\| 2 +\|", section)  # both runs answered both problems
    single = tmp_path / "single"
    assert main(["report", str(tmp_path / "a"), "--out", str(single), "-q"]) == 0
    assert "## Comparing runs" not in (single / "report.md").read_text(encoding="utf-8")  # one run: nothing
