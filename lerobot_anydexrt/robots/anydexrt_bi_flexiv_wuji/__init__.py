"""LeRobot robot `anydexrt_bi_flexiv_wuji`: two Flexiv arms with dexterous hands, one `anydexrt_flexiv_wuji` per side.

Importing the package registers the config with LeRobot; LeRobot finds the device class here by
stripping `Config` from the config class name.
"""

from lerobot_anydexrt.robots.anydexrt_bi_flexiv_wuji.anydexrt_bi_flexiv_wuji import AnyDexRTBiFlexivWuji
from lerobot_anydexrt.robots.anydexrt_bi_flexiv_wuji.config_anydexrt_bi_flexiv_wuji import AnyDexRTBiFlexivWujiConfig

__all__ = ["AnyDexRTBiFlexivWuji", "AnyDexRTBiFlexivWujiConfig"]
