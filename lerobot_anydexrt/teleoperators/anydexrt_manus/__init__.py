"""The `anydexrt_manus` teleoperator: MANUS glove + Vive tracker, AnyDexRT retargeting, safety pipeline."""

from .anydexrt_manus import AnyDexRTManus
from .config_anydexrt_manus import AnyDexRTManusConfig

__all__ = ["AnyDexRTManus", "AnyDexRTManusConfig"]
