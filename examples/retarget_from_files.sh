#!/usr/bin/env bash
# Offline retargeting with the CLI, on simulated glove data (no hardware).
set -euo pipefail
out=${1:-outputs/example}
mkdir -p "$out"
# Operator 0 records 6000 glove frames and performs the anchor poses; operator 1 is held out.
anydexrt operator --out "$out/train.npz" --n 6000 --seed 0 --operator 0 --anchors "$out/anchors.npz"
anydexrt operator --out "$out/test.npz" --n 1000 --seed 1 --operator 1
anydexrt train --hand wuji --human "$out/train.npz" --anchors "$out/anchors.npz" --out "$out/wuji"
anydexrt eval --artifact "$out/wuji" --human "$out/test.npz" --json
anydexrt retarget --artifact "$out/wuji" --human "$out/test.npz" --out "$out/test_joints.npz"
