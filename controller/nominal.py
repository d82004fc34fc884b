"""The controller's nominal model: the plant's reduced models with nominal parameters.

The controller knows the arm's geometry and its nominal masses (the end-effector without
payload), never the true state of the plant beyond the measured q and q̇. It evaluates the
reduced model of the locking mode it commands (paper eq. 2.5, 2.8, 2.10) as
q̈_controlled = f̂ + b̂ τ1.
"""

from __future__ import annotations

from ..plant.arm import ArmParameters, constants_of
from ..plant.reduced import DEFAULT_MIN_COUPLING, reduced_model_of


class NominalModel:
    """Callable ``(controlled_joint, q, qd) -> (f_hat, b_hat)`` of the nominal arm.

    Parameters
    ----------
    arm : plant.arm.ArmParameters, optional
        Nominal parameters (default: the paper's arm, horizontal plane).
    min_coupling : float, optional
        Smallest accepted |coupling inertia| (kg·m²); below it the call raises
        :class:`plant.reduced.CouplingSingularityError` (default: the plant's).
    """

    def __init__(self, arm=None, min_coupling=None):
        self.arm = ArmParameters() if arm is None else arm
        min_coupling = DEFAULT_MIN_COUPLING if min_coupling is None else float(min_coupling)
        if not min_coupling > 0.0:
            raise ValueError(f"min_coupling = {min_coupling!r} must be > 0")
        self.min_coupling = min_coupling
        # The arm is frozen: its configuration-independent products are computed once.
        self._constants = constants_of(self.arm)

    def __call__(self, controlled_joint, q, qd):
        return reduced_model_of(controlled_joint, q, qd, self._constants, self.min_coupling)
