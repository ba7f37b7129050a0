"""`hands check`: the seven built-in hands pass; a hand turned away from the convention fails the right checks."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from lerobot_anydexrt.hands import HandModel
from lerobot_anydexrt.hands.check import check_hand


def _failed(report) -> set[str]:
    return {c.name for c in report.checks if not c.passed}


def test_all_builtin_hands_pass(hands):
    for hand in hands.values():
        report = check_hand(hand)
        assert report.ok, (hand.name, _failed(report))
        text = report.format()
        assert f"hand {hand.name}: {hand.dof} actuated joints" in text
        assert all(f"  {finger}: tip link {hand.spec.fingers[finger].tip_link}" in text for finger in hand.fingers)


def test_ability_fails_without_its_base_rotation(hands):
    report = check_hand(HandModel(replace(hands["ability"].spec, base_rotation=(0.0, 0.0, 0.0))))
    assert _failed(report) == {"index at larger y than pinky", "palm normal +x (fingers curl toward +x)"}


def test_a_hand_upside_down_fails_the_z_and_palm_checks(hands):
    report = check_hand(HandModel(replace(hands["wuji"].spec, base_rotation=(0.0, np.pi, 0.0))))
    failed = _failed(report)
    assert "fingertips toward +z at neutral" in failed and "palm normal +x (fingers curl toward +x)" in failed
    assert "[FAIL] fingertips toward +z at neutral" in report.format()
