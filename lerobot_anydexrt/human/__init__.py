"""The human side: fingertip data and its files, a parametric hand, simulated operators, anchors,
pinch poses and a simulated glove (human data without a glove)."""
