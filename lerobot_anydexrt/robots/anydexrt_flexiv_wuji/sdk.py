"""Import a vendor SDK only when its backend is chosen, with one message naming the extra to install.

The Flexiv and Wuji SDKs are optional extras: the mock and CAN backends, the tests and `make demo`
must work without them, so no module imports them at import time.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from lerobot_anydexrt.errors import HardwareError

DISTRIBUTION = "lerobot_teleoperator_anydexrt"


def require_sdk(module: str, extra: str, backend: str) -> ModuleType:
    """Return the imported SDK `module`, or raise `HardwareError` telling the user which extra installs it."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise HardwareError(
            f"The {backend} backend needs the `{module}` SDK, which is not installed ({exc}); "
            f"install it with `pip install '{DISTRIBUTION}[{extra}]'` or choose a mock backend."
        ) from exc
