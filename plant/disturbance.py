"""Model uncertainty, joint friction and disturbance torques of the arm (all off by default).

- :class:`Uncertainty`, the paper's structured uncertainty (eq. 5.2-5.4): the plant's
  Coriolis+gravity vector ``c`` is scaled by ``1 + f_uncertainty sin(2πt/period)`` and the
  actuator torque ``τ1`` by ``1 + b_uncertainty sin(2πt/period)``. With joint 2 locked the
  reduced model (eq. 2.5) is linear in ``c`` and in ``τ1``, so ``f`` and ``b`` are scaled by
  exactly these factors, which is eq. 5.2-5.3.
- :class:`Friction`, viscous plus Coulomb torque ``-v q̇ - C tanh(q̇ / w)`` on every joint
  (the brakes' holding torque is separate). Coulomb friction is smoothed over the speed
  ``w`` rather than modelled with exact sticking: the brakes already carry the stick-slip
  events, and the smooth law keeps the right-hand side continuous for RK4. Its stiffness
  ``C / w`` limits the internal step to about ``2.8 I w / C`` for an inertia ``I``.
- :class:`RandomTorque`, a seeded normal torque on joint 1, redrawn once per internal step
  and held over it (its standard deviation is per draw, so the spectrum depends on the
  internal step).
- :class:`HighFrequencyTorque`, ``A sin(2π f t)`` on joint 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * math.pi

RANDOM_BATCH = 256
"""Random torques drawn per numpy call."""


def _require(condition, name, value, requirement):
    if not condition:
        raise ValueError(f"{name} = {value!r} must be {requirement}")


@dataclass(frozen=True)
class Uncertainty:
    """Time-varying scaling of ``c`` and ``τ1`` (paper eq. 5.2-5.3).

    Parameters
    ----------
    f_uncertainty, b_uncertainty : float
        Relative amplitudes (1) of the scaling of ``c`` and of ``τ1``.
    period : float
        Period (s) of the sinusoid, > 0.
    """

    f_uncertainty: float = 0.0
    b_uncertainty: float = 0.0
    period: float = 3.0

    def __post_init__(self):
        _require(math.isfinite(self.f_uncertainty), "f_uncertainty", self.f_uncertainty,
                 "finite")
        _require(math.isfinite(self.b_uncertainty), "b_uncertainty", self.b_uncertainty,
                 "finite")
        _require(math.isfinite(self.period) and self.period > 0.0, "uncertainty_period",
                 self.period, "finite and > 0")

    @property
    def active(self) -> bool:
        return self.f_uncertainty != 0.0 or self.b_uncertainty != 0.0

    def factors(self, t: float) -> tuple[float, float]:
        """``(c_factor, tau_factor)`` at time ``t`` (s)."""
        s = math.sin(TWO_PI * t / self.period)
        return 1.0 + self.f_uncertainty * s, 1.0 + self.b_uncertainty * s


@dataclass(frozen=True)
class Friction:
    """Viscous and smoothed Coulomb friction, the same on every joint.

    Parameters
    ----------
    viscous : float
        Viscous coefficient (N·m·s/rad), >= 0.
    coulomb : float
        Coulomb torque (N·m), >= 0.
    smoothing_speed : float
        Speed (rad/s) over which the Coulomb torque changes sign, > 0.
    """

    viscous: float = 0.0
    coulomb: float = 0.0
    smoothing_speed: float = 0.01

    def __post_init__(self):
        _require(math.isfinite(self.viscous) and self.viscous >= 0.0, "friction_viscous",
                 self.viscous, "finite and >= 0")
        _require(math.isfinite(self.coulomb) and self.coulomb >= 0.0, "friction_coulomb",
                 self.coulomb, "finite and >= 0")
        _require(math.isfinite(self.smoothing_speed) and self.smoothing_speed > 0.0,
                 "friction_smoothing_speed", self.smoothing_speed, "finite and > 0")

    @property
    def active(self) -> bool:
        return self.viscous != 0.0 or self.coulomb != 0.0

    def torque(self, qd: float) -> float:
        """Friction torque (N·m) on a joint turning at ``qd`` (rad/s)."""
        return -self.viscous * qd - self.coulomb * math.tanh(qd / self.smoothing_speed)


@dataclass(frozen=True)
class HighFrequencyTorque:
    """Sinusoidal disturbance torque on joint 1.

    Parameters
    ----------
    amplitude : float
        Amplitude (N·m), >= 0.
    frequency : float
        Frequency (Hz), > 0.
    """

    amplitude: float = 0.0
    frequency: float = 25.0

    def __post_init__(self):
        _require(math.isfinite(self.amplitude) and self.amplitude >= 0.0,
                 "hf_disturbance_amplitude", self.amplitude, "finite and >= 0")
        _require(math.isfinite(self.frequency) and self.frequency > 0.0,
                 "hf_disturbance_frequency", self.frequency, "finite and > 0")

    @property
    def active(self) -> bool:
        return self.amplitude != 0.0

    def torque(self, t: float) -> float:
        """Disturbance torque (N·m) at time ``t`` (s)."""
        return self.amplitude * math.sin(TWO_PI * self.frequency * t)


class RandomTorque:
    """Seeded normal disturbance torque, one draw per internal step.

    The draws come from a ``numpy.random.Generator`` (PCG64) in batches of
    :data:`RANDOM_BATCH` (one numpy call per draw would cost more than the arm's dynamics);
    the state is the generator's state before the current batch plus the position in it.

    Parameters
    ----------
    std : float
        Standard deviation (N·m) of each draw, >= 0.
    seed : int
        Seed of the generator, >= 0.
    """

    def __init__(self, std: float = 0.0, seed: int = 0):
        _require(math.isfinite(std) and std >= 0.0, "disturbance_std", std,
                 "finite and >= 0")
        _require(float(seed).is_integer() and seed >= 0, "disturbance_seed", seed,
                 "an integer >= 0")
        self.std = float(std)
        self.seed = int(seed)
        self.reset()

    @property
    def active(self) -> bool:
        return self.std != 0.0

    def reset(self) -> None:
        """Restart the sequence from the seed."""
        self._rng = np.random.Generator(np.random.PCG64(self.seed))
        self._refill()

    def _refill(self):
        self._batch_start = self._rng.bit_generator.state
        self._batch = (self.std * self._rng.standard_normal(RANDOM_BATCH)).tolist()
        self._index = 0

    def draw(self) -> float:
        """Next disturbance torque (N·m)."""
        if self._index == RANDOM_BATCH:
            self._refill()
        value = self._batch[self._index]
        self._index += 1
        return value

    def get_state(self) -> dict:
        """The position in the sequence (JSON-serialisable)."""
        return {"batch_start": self._batch_start, "index": self._index}

    def set_state(self, state: dict) -> None:
        """Restore a position from :meth:`get_state`."""
        self._rng.bit_generator.state = state["batch_start"]
        self._refill()
        self._index = int(state["index"])
