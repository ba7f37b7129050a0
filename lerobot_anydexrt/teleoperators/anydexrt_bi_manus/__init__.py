"""The `anydexrt_bi_manus` teleoperator: two MANUS gloves and two Vive trackers, one `anydexrt_manus` per hand."""

from .anydexrt_bi_manus import AnyDexRTBiManus
from .config_anydexrt_bi_manus import AnyDexRTBiManusConfig

__all__ = ["AnyDexRTBiManus", "AnyDexRTBiManusConfig"]
