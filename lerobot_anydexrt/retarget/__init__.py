"""The AnyDexRT method: normalisation, mapper, losses, robot anchors, contact classifier, solver, training,
artifacts and the runtime `Retargeter` (see `docs/architecture.md`)."""

from lerobot_anydexrt.retarget.retargeter import Retargeter, TableRef
from lerobot_anydexrt.retarget.solver import FingerSolver, SolverConfig

__all__ = ["FingerSolver", "Retargeter", "SolverConfig", "TableRef"]
