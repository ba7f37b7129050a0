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


TINY_STUDY = [
    "--hands", "wuji", "--seeds", "2", "--rotations", "--train-frames", "300", "--contact-poses", "200",
    "--held-out", "1", "--eval-frames", "4", "--pinch-frames", "10", "--steps", "4", "--f2f-frames", "10",
    "--ik-latency-frames", "3", "--spread-points", "4",
]  # fmt: skip


def test_the_retargeter_study_page_is_its_json_rendered_and_a_rerun_resumes(tmp_path, capsys):
    from lerobot_anydexrt.bench import retargeter_page, retargeter_study

    out, cache = tmp_path / "docs", tmp_path / "cache"
    assert retargeter_study.main([*TINY_STUDY, "--cache", str(cache), "--out", str(out)]) == 0
    page, blob = out / retargeter_page.PAGE, (out / retargeter_page.PAGE).with_suffix(".json")
    data = json.loads(blob.read_text(encoding="utf-8"))
    assert retargeter_page.render(data) == page.read_text(encoding="utf-8")
    run = data["run"]
    for field in ("command", "date", "code_fingerprint", "machine"):
        assert run[field] and str(run[field]) in page.read_text(encoding="utf-8")
    assert [(r["hand"], r["seed"]) for r in data["results"]] == [("wuji", 0), ("wuji", 1)]
    base = data["results"][0]
    assert set(base["solvers"]) == set(retargeter_study.SOLVER_VARIANTS) and "peer" in base and "pinch" in base
    assert "probe_mapped" in data["results"][1] and "solvers" not in data["results"][1]  # seed 0 only
    cached = sorted(p.stat().st_mtime_ns for p in cache.rglob("*.json"))
    page.unlink()
    assert retargeter_study.main(["--render-only", "--out", str(out)]) == 0
    assert retargeter_page.render(data) == page.read_text(encoding="utf-8")
    assert retargeter_study.main([*TINY_STUDY, "--cache", str(cache), "--out", str(out)]) == 0
    assert sorted(p.stat().st_mtime_ns for p in cache.rglob("*.json")) == cached  # nothing recomputed
