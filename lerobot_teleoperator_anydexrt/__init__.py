"""Imported by LeRobot's plugin discovery (distribution names starting with `lerobot_teleoperator_`).

Importing it registers the `anydexrt_manus` and `anydexrt_bi_manus` teleoperators and the
`anydexrt_flexiv_wuji` and `anydexrt_bi_flexiv_wuji` robots.
"""

import lerobot_anydexrt.robots.anydexrt_bi_flexiv_wuji  # noqa: F401  (registers the two-armed robot)
import lerobot_anydexrt.robots.anydexrt_flexiv_wuji  # noqa: F401  (registers the robot)
import lerobot_anydexrt.teleoperators.anydexrt_bi_manus  # noqa: F401  (registers the two-handed teleoperator)
import lerobot_anydexrt.teleoperators.anydexrt_manus  # noqa: F401  (registers the teleoperator)
