"""User-facing errors: one sentence that says what is wrong and what to do.

Every module raises `AnyDexRTError` (or a subclass) for bad input; the CLI and the LeRobot devices
print its message without a traceback. Programming errors stay ordinary exceptions.
"""


class AnyDexRTError(Exception):
    """An error caused by the user's input, files or hardware, with an actionable message."""


class HandSpecError(AnyDexRTError):
    """A hand spec or its URDF is missing, malformed or inconsistent."""


class HumanDataError(AnyDexRTError):
    """A human data file is missing, malformed or not in metres."""


class ArtifactError(AnyDexRTError):
    """A trained retargeter artifact is missing, damaged, of an unknown version or for another hand."""


class HardwareError(AnyDexRTError):
    """A device, SDK or bus is missing or misbehaves."""


class SideError(AnyDexRTError):
    """Devices, hand model, retargeter or glove stream disagree on which hand (left or right) they serve."""
