"""LeRobot robot `anydexrt_flexiv_wuji`: Flexiv arm (mock | flexiv) + dexterous hand (mock | wuji | can).

Importing the package registers the config with LeRobot; LeRobot finds the device class here by
stripping `Config` from the config class name.
"""

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.config_anydexrt_flexiv_wuji import AnyDexRTFlexivWujiConfig

__all__ = ["AnyDexRTFlexivWuji", "AnyDexRTFlexivWujiConfig"]
