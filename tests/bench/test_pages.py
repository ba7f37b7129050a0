"""Every benchmark page in docs/ is what its JSON beside it renders to (no figure typed in by hand)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lerobot_anydexrt.bench import geort_page, report

DOCS = Path(__file__).resolve().parents[2] / "docs"
PAGES = [
    (DOCS / "quick" / "benchmarks.md", report.render),
    (DOCS / "bench-geort.md", geort_page.render),
]


@pytest.mark.parametrize(("page", "render"), PAGES, ids=[p.relative_to(DOCS).as_posix() for p, _ in PAGES])
def test_the_page_re_renders_from_its_json(page: Path, render):
    data = json.loads(page.with_suffix(".json").read_text(encoding="utf-8"))
    assert render(data) == page.read_text(encoding="utf-8")
