"""Bad plugin options on `lerobot-record`'s command line: the plugin's one sentence, no traceback, and no
dataset folder left behind (every check runs while LeRobot parses the config, before it creates one)."""

import subprocess

import pytest

from lerobot_anydexrt.teleoperators.anydexrt_manus.demo_record import lerobot_script

CASES = {
    "unknown glove": (["--teleop.glove=foo"], "--teleop.glove='foo' is not one of sim, replay, live"),
    "unknown teleop hand": (["--teleop.hand=foo"], "--teleop.hand='foo' is neither a built-in hand"),
    "unknown robot hand backend": (["--robot.hand=foo"], "Unknown hand backend 'foo'; set --robot.hand to one of"),
    "unknown robot hand": (["--robot.hand_kind=foo"], "--robot.hand_kind='foo' is neither a built-in hand"),
    "missing replay file": (
        ["--teleop.glove=replay", "--teleop.replay_path=/nonexistent/glove.npz"],
        "--teleop.replay_path='/nonexistent/glove.npz' does not exist",
    ),
    "glove rate 0": (["--teleop.glove_rate=0"], "--teleop.glove_rate=0.0 must be a positive frame rate in Hz"),
    "teleop hand differs from the robot's": (
        ["--robot.hand_kind=leap"],
        "--teleop.hand='wuji' retargets to another hand than the robot's --robot.hand_kind='leap'",
    ),
    "teleop side differs from the robot's": (
        ["--teleop.side=left", "--robot.side=right"],
        "the teleop serves the left hand but the robot the right hand; give both the same side",
    ),
    "two-handed teleop on a one-handed robot": (
        ["--teleop.type=anydexrt_bi_manus"],
        "the teleop serves both hands but the robot the right hand",
    ),
    "calibration id without calibration": (
        ["--teleop.id=alcie"],
        "--teleop.id='alcie' has no calibration in",
    ),
}


BASE = [
    "--robot.type=anydexrt_flexiv_wuji",
    "--teleop.type=anydexrt_manus",
    "--dataset.repo_id=local/bad",
    "--dataset.single_task=t",
    "--dataset.push_to_hub=false",
    "--play_sounds=false",
]


@pytest.mark.parametrize("case", CASES)
def test_bad_option_fails_while_lerobot_record_parses_its_config(case):
    """The parse `lerobot-record` runs first (draccus): it fails with the plugin's sentence in its message."""
    import draccus
    from lerobot.scripts.lerobot_record import RecordConfig

    flags, sentence = CASES[case]
    with pytest.raises(draccus.utils.ParsingError) as exc:
        draccus.parse(RecordConfig, args=BASE + flags)
    assert sentence in str(exc.value)
    if case == "calibration id without calibration":
        assert "lerobot-calibrate --teleop.type=anydexrt_manus --teleop.id=alcie" in str(exc.value)
        assert "--teleop.default_retargeter=true" in str(exc.value)


@pytest.mark.parametrize(
    "case", ["unknown glove", "teleop hand differs from the robot's", "teleop side differs from the robot's"]
)
def test_lerobot_record_prints_the_sentence_without_a_traceback_and_writes_nothing(case, tmp_path):
    flags, sentence = CASES[case]
    root = tmp_path / "dataset"
    args = [lerobot_script("lerobot-record"), *BASE, f"--dataset.root={root}", *flags]
    out = subprocess.run(args, capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    text = out.stdout + out.stderr
    assert out.returncode != 0, text
    assert sentence in text and "Traceback" not in text, text
    assert not any(tmp_path.iterdir())
