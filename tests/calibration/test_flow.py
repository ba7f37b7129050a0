"""The headless calibration end to end: simulated operator, storage where the teleoperator looks, aborts."""

import numpy as np
import pytest

from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.calibration.prompter import Answer, CalibrationAborted

from .conftest import make_teleop


def test_headless_calibration_stores_everything_the_teleoperator_needs(calibrated):
    from lerobot_anydexrt.calibration.captures import load_captures
    from lerobot_anydexrt.retarget import Retargeter
    from lerobot_anydexrt.teleoperators.anydexrt_manus.artifact import resolve_artifact

    teleop, folder = calibrated
    assert folder.name == "op1.anydexrt" and not (folder.parent / "op1.json").exists()
    meta = store.read_meta(folder)
    assert meta["glove"] == "sim" and meta["settings"]["anchor_lambda"] == 2.0
    captures = load_captures(folder)
    per_finger = captures.human.meta["samples_per_finger"]
    assert set(per_finger) == {"thumb", "index", "middle", "ring", "pinky"} and min(per_finger.values()) >= 60
    assert len(captures.human_holdout) > 0 and captures.contact.labels.any() and not captures.contact.labels.all()
    # The teleoperator resolves this id's calibration, not the simulated-operator default.
    assert resolve_artifact(teleop.config, teleop.calibration_dir, teleop.id) == store.artifact_dir(folder, "wuji")
    retargeter = Retargeter.load(store.artifact_dir(folder, "wuji"))
    q = retargeter.retarget(captures.human.fingertips[0])
    assert q.shape == (len(retargeter.joint_names),) and np.all(np.isfinite(q))


class _Scripted:
    """The simulated operator, except that the operator answers `script[position]` where the script says so."""

    def __init__(self, inner, script):
        self.inner, self.script, self.asked = inner, dict(script), []

    def ask(self, step, position, total):
        self.asked.append(position)
        answer = self.script.pop(position, None)
        return answer if answer is not None else self.inner.ask(step, position, total)

    def rejected(self, step, reason):
        self.inner.rejected(step, reason)

    def info(self, message):
        pass


def _session(teleop, script):
    from lerobot_anydexrt.calibration.flow import run_calibration
    from lerobot_anydexrt.calibration.sim import PosingGlove, SimPrompter, VirtualClock
    from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sim import sim_glove_session

    clock = VirtualClock()
    glove = PosingGlove(sim_glove_session("manus", 0), 100.0, clock)
    glove.start()
    prompter = _Scripted(SimPrompter(glove, clock), script)
    folder = store.calibration_folder(teleop.calibration_dir, teleop.id)
    return prompter, lambda: run_calibration(
        glove,
        prompter,
        teleop.hand,
        "wuji",
        folder,
        teleop.config.calibration,
        clock,
        clock.sleep,
        log=lambda m: None,
        render_targets=False,
    )


def test_abort_keeps_the_previous_calibration(calibrated):
    teleop, folder = calibrated
    before = {p.relative_to(folder): p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}
    prompter, run = _session(teleop, {1: Answer.REDO, 2: Answer.ABORT})
    with pytest.raises(CalibrationAborted, match="unchanged"):
        run()
    assert prompter.asked == [0, 1, 0, 1, 2]  # r went back one step, q stopped
    after = {p.relative_to(folder): p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}
    assert after == before
    assert sorted(p.name for p in folder.parent.iterdir()) == [folder.name]


def test_terminal_prompter_keys():
    import io

    from lerobot_anydexrt.calibration.prompter import Step, TerminalPrompter

    replies = iter(["x", "", "r", "q"])
    out = io.StringIO()
    prompter = TerminalPrompter(read=lambda prompt: next(replies), out=out)
    step = Step("open", None, "Open your hand.")
    assert [prompter.ask(step, 0, 3) for _ in range(3)] == [Answer.CAPTURE, Answer.REDO, Answer.ABORT]
    assert "please press Enter, r or q" in out.getvalue() and "[1/3] Open your hand." in out.getvalue()
    eof = TerminalPrompter(read=lambda prompt: (_ for _ in ()).throw(EOFError()), out=out)
    assert eof.ask(step, 0, 1) is Answer.ABORT


def test_replay_glove_cannot_calibrate(tmp_path):
    from lerobot_anydexrt.calibration.session import calibrate_teleoperator

    (tmp_path / "x.npz").write_bytes(b"")  # the config checks that the file exists
    teleop = make_teleop(tmp_path, glove="replay", replay_path=tmp_path / "x.npz")
    with pytest.raises(store.CalibrationError, match="cannot follow calibration prompts"):
        calibrate_teleoperator(teleop)


def test_lerobot_calibrate_runs_the_guided_flow_headless(calibrated, tmp_path):
    """The real console script: plugin discovery, connect(calibrate=False), calibrate(), disconnect()."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from .conftest import SMALL

    _, folder = calibrated
    calib_dir = tmp_path / "cal"
    args = [
        str(Path(sys.executable).parent / "lerobot-calibrate"),
        "--teleop.type=anydexrt_manus",
        "--teleop.id=cli1",
        f"--teleop.calibration_dir={calib_dir}",
        "--teleop.glove=sim",
        "--teleop.calibration.anchor_lambda=1.5",
        f"--teleop.artifact={store.artifact_dir(folder, 'wuji')}",  # connect() loads it instead of building a default
        *[f"--teleop.calibration.{k}={v}" for k, v in SMALL.items()],
        "--teleop.calibration.report=false",
    ]
    out = subprocess.run(
        args, capture_output=True, text=True, timeout=900, stdin=subprocess.DEVNULL, env=os.environ.copy()
    )
    assert out.returncode == 0, (out.stdout[-3000:], out.stderr[-3000:])
    written = store.calibration_folder(calib_dir, "cli1")
    assert f"calibration saved: {written}" in out.stdout
    assert (written / "wuji" / "manifest.json").is_file() and not (calib_dir / "cli1.json").exists()
    assert store.read_meta(written)["settings"]["anchor_lambda"] == 1.5
    # Bad input ends lerobot-calibrate with one sentence, no traceback, and leaves the calibration alone.
    before = sorted(p.name for p in written.iterdir())
    bad = subprocess.run(
        [*args, "--teleop.calibration.explore_max_s=0.5"],
        capture_output=True,
        text=True,
        timeout=900,
        stdin=subprocess.DEVNULL,
        env=os.environ.copy(),
    )
    assert (
        bad.returncode != 0
        and "calibration not saved:" in bad.stderr
        and "distinct samples of the thumb" in bad.stderr
        and "Traceback" not in bad.stderr
    )
    assert sorted(p.name for p in written.iterdir()) == before
