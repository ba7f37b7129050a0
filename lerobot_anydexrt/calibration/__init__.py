"""Anchor calibration run by `lerobot-calibrate --teleop.type=anydexrt_manus` (the paper's appendix D).

Modules, in the order a session uses them: `settings` (every knob), `prompter` (terminal or simulated
operator), `capture` (still windows, NaN / frozen checks), `explore` (per-finger samples and coverage),
`anchors` (targets, pictures, P1 captures -> P2 / P3 pairs), `flow` (the session), `retrain` (training
from captures, `anydexrt train --from-calibration`), `store` (the `{id}.anydexrt/` folder, staged
replacement), `report` (figures and Markdown), `session` (the teleoperator's `calibrate()` hook).
Kept import-light: the teleoperator's config imports `settings`.
"""
