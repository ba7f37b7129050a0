"""Train a retargeter on simulated glove data and retarget frame by frame, as a teleop loop would."""

import numpy as np

from lerobot_anydexrt import Retargeter, load_hand
from lerobot_anydexrt.human.anchors import human_anchors
from lerobot_anydexrt.human.glove import SimulatedGlove
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.human.recording import record
from lerobot_anydexrt.retarget.training import TrainConfig, train

hand = load_hand("wuji")  # or a path to your own spec YAML
operator = SimulatedOperator.create(0)
recording = record(operator, 6000, seed=0).measured  # HumanData: fingertips (N, 5, 3), frames, keypoints
anchors = human_anchors(operator, np.random.default_rng(0), measure=SimulatedGlove(operator).keypoints)

retargeter = Retargeter.from_trained(train(hand, recording, anchors, TrainConfig(seed=0)), hand)
retargeter.save("outputs/example-python/wuji")

stream = record(SimulatedOperator.create(1), 200, seed=1).measured.fingertips
retargeter.reset()
for fingertips in stream:  # (5, 3) metres in the wrist frame
    q = retargeter.retarget(fingertips)  # (D,) joint targets, ordered as retargeter.joint_names
print(dict(zip(retargeter.joint_names, np.round(q, 3))))
