"""`qpbench report`: a self-contained HTML page (valid, every figure embedded) and the same in Markdown."""

from __future__ import annotations

import base64
import re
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
    base = tmp_path_factory.mktemp("report")
    run = [
        "run",
        "--solver",
        "daqp",
        "--solver",
        "osqp",
        "--solver",
        "rnn-generic",
        "--profile",
        "mid",
        "--repeats",
        "1",
        "--no-progress",
        "--out",
        str(base / "run"),
    ]
    assert main(run) == 0
    assert main(["report", str(base / "run"), "--out", str(base / "report"), "--quick"]) == 0
    return base / "report"


def test_html_is_well_formed_self_contained_and_embeds_every_figure(report):
    text = (report / "index.html").read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>") and '<meta charset="utf-8">' in text
    checker = StrictChecker()
    checker.feed(text)
    checker.close()
    assert not checker.errors and checker.stack == []
    figures = sorted((report / "figures").glob("*.png"))
    assert len(checker.images) == len(figures) >= 13  # times, 6 RNN curves, 6 closed loops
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


def test_report_of_a_missing_run_is_one_error_line(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nothing"), "--out", str(tmp_path / "r"), "--quick"]) == 2
    assert "no results file" in capsys.readouterr().err
