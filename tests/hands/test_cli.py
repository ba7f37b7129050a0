"""`anydexrt hands` and `anydexrt hands check` through the CLI entry point."""

from __future__ import annotations

import copy
import re

import pytest

from lerobot_anydexrt import settings
from lerobot_anydexrt.cli import main

from .conftest import SHARED_HANDS, TOY_SPEC, TOY_URDF


def test_list_shows_every_builtin_hand_with_dof_and_fingers(capsys):
    assert main(["hands"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^wuji +20  thumb, index, middle, ring, pinky$", out, re.M)
    assert re.search(r"^wuji_left +20  thumb, index, middle, ring, pinky$", out, re.M)
    assert re.search(r"^allegro +16  thumb, index, middle, ring$", out, re.M)
    assert len(out.strip().splitlines()) == 9  # header + seven hands + Wuji's left hand


def test_check_builtin_hands_passes(capsys):
    assert main(["hands", "check", "leap", "shadow"]) == 0
    out = capsys.readouterr().out
    assert "hand leap: 16 actuated joints" in out and "hand shadow: 24 actuated joints" in out
    assert "fixed joints WRJ1=0, WRJ2=0" in out and "FAIL" not in out


def test_check_reports_a_failing_convention_with_exit_status_1(write_spec, capsys):
    spec = copy.deepcopy(TOY_SPEC)
    spec["base_rotation"] = [0.0, 3.141592653589793, 0.0]  # upside down
    assert main(["hands", "check", str(write_spec(spec, TOY_URDF))]) == 1
    assert "[FAIL] fingertips toward +z" in capsys.readouterr().out


def test_bad_spec_prints_one_line_without_traceback(write_spec, capsys):
    spec = copy.deepcopy(TOY_SPEC)
    spec["fingers"]["ring"]["tip_link"] = "ring_tipp"
    path = write_spec(spec, TOY_URDF)
    assert main(["hands", "check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: hand spec") and "ring_tipp" in err and str(path) in err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_hand_dir_option_overrides_the_environment(monkeypatch, capsys, tmp_path):
    monkeypatch.delenv(settings.HAND_DIR_ENV)
    try:
        assert main(["hands", "check", "--hand-dir", str(SHARED_HANDS), "xhand"]) == 0
        assert main(["hands", "--hand-dir", str(tmp_path)]) == 0
        out = capsys.readouterr().out
        assert re.search(r"^xhand +\?", out, re.M) and "note: xhand:" in out and re.search(r"^wuji +20", out, re.M)
    finally:
        settings.set_hand_asset_dir(None)


def test_help_documents_every_option(capsys):
    for argv in (["hands", "--help"], ["hands", "check", "--help"]):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--hand-dir DIR" in out and "SPEC_OR_NAME" in out and "exits 1 if a" in out
