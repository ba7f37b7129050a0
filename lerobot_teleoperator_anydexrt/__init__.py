"""Imported by LeRobot's plugin discovery (distribution names starting with `lerobot_teleoperator_`).

Importing it registers the `anydexrt_manus` teleoperator and the `anydexrt_flexiv_wuji` robot.
"""

import lerobot_anydexrt.robots.anydexrt_flexiv_wuji  # noqa: F401  (registers the robot)
import lerobot_anydexrt.teleoperators.anydexrt_manus  # noqa: F401  (registers the teleoperator)
