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
  internal step). Its stream is this project's own, defined below so that the C twin
  (``plant/native/disturbance.c``) draws the same numbers bit for bit.
- :class:`HighFrequencyTorque`, ``A sin(2π f t)`` on joint 1.

The random stream
    SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
    OOPSLA 2014) over 64-bit words, all arithmetic mod 2^64::

        next():  state += 0x9E3779B97F4A7C15
                 z = state
                 z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9
                 z = (z ^ (z >> 27)) * 0x94D049BB133111EB
                 return z ^ (z >> 31)

    The initial state is ``mix(seed + 0x9E3779B97F4A7C15)`` (``mix`` the last three lines:
    the first output of a SplitMix64 started at ``seed``), so that nearby seeds give
    unrelated streams. Word ``i`` (0, 1, ...) is therefore ``mix(state0 + (i + 1) γ)``
    and can be computed directly. Draw ``k`` is the Box-Muller normal of words ``2k`` and
    ``2k + 1``::

        u1 = ((w_2k >> 11) + 0.5) * 2^-53        in (0, 1]  (1 only by round-to-even)
        u2 = (w_2k+1 >> 11) * 2^-53               in [0, 1)
        torque = std * (sqrt(-2 log u1) * cos(2π u2))

    with ``2π`` the double ``2.0 * math.pi`` and log, sqrt, cos the C library's
    (``math.log``, ``math.sqrt``, ``math.cos`` here, libm's in C: the same functions, so
    the same bits). The generator's state is ``(seed, k)``, exact and trivial to save.

    It replaced numpy's PCG64 ``standard_normal``: that one is a ziggurat over numpy's
    tables, which C could reproduce only by copying them, and numpy does not promise its
    Generator streams stable across versions. The integer words are computed a batch at a
    time with numpy's uint64 arithmetic (which wraps mod 2^64 exactly); the transcendental
    part stays with ``math`` because numpy's vectorised log/cos may differ from libm in the
    last bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * math.pi

RANDOM_BATCH = 256
"""Random torques computed per batch (a few numpy calls)."""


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

    The draws are the SplitMix64/Box-Muller stream of the module docstring, computed in
    batches of :data:`RANDOM_BATCH` (one numpy call per draw would cost more than the
    arm's dynamics). The state is the stream's seed and the index of the next draw.

    Parameters
    ----------
    std : float
        Standard deviation (N·m) of each draw, >= 0.
    seed : int
        Seed of the stream, an integer in [0, 2^64).
    """

    def __init__(self, std: float = 0.0, seed: int = 0):
        _require(math.isfinite(std) and std >= 0.0, "disturbance_std", std,
                 "finite and >= 0")
        _require(_is_seed(seed), "disturbance_seed", seed, "an integer in [0, 2^64)")
        self.std = float(std)
        self.seed = int(seed)
        self.reset()

    @property
    def active(self) -> bool:
        return self.std != 0.0

    def reset(self) -> None:
        """Restart the sequence from the seed."""
        self._seek(self.seed, 0)

    def _seek(self, seed, index):
        self._stream_seed = seed
        self._state0 = stream_start(seed)
        self._batch_first = index  # the index of self._batch[0]
        self._batch = []  # computed at the first draw (an unused stream costs nothing)
        self._position = 0

    def _normals(self, first):
        """``std`` times draws ``first .. first + RANDOM_BATCH - 1``, as Python floats."""
        words = stream_words(self._state0, 2 * first, 2 * RANDOM_BATCH)
        u1 = (((words[0::2] >> _MANTISSA_SHIFT).astype(np.float64) + 0.5)
              * _TWO_TO_MINUS_53).tolist()
        angle = (TWO_PI * ((words[1::2] >> _MANTISSA_SHIFT).astype(np.float64)
                           * _TWO_TO_MINUS_53)).tolist()
        std, log, sqrt, cos = self.std, math.log, math.sqrt, math.cos
        return [std * (sqrt(-2.0 * log(a)) * cos(b)) for a, b in zip(u1, angle)]

    def draw(self) -> float:
        """Next disturbance torque (N·m)."""
        if self._position == len(self._batch):
            self._batch_first += self._position
            self._batch = self._normals(self._batch_first)
            self._position = 0
        value = self._batch[self._position]
        self._position += 1
        return value

    def get_state(self) -> dict:
        """The position in the sequence (JSON-serialisable): the stream's seed and the
        index of the next draw."""
        return {"seed": self._stream_seed, "index": self._batch_first + self._position}

    def set_state(self, state: dict) -> None:
        """Restore a position from :meth:`get_state`."""
        seed, index = state["seed"], state["index"]
        _require(_is_seed(seed), "rng seed", seed, "an integer in [0, 2^64)")
        _require(_is_seed(index), "rng index", index, "an integer in [0, 2^64)")
        self._seek(int(seed), int(index))


# -- the stream (module docstring) ------------------------------------------------------

SPLITMIX_GAMMA = 0x9E3779B97F4A7C15
SPLITMIX_MUL1 = 0xBF58476D1CE4E5B9
SPLITMIX_MUL2 = 0x94D049BB133111EB
_MASK64 = (1 << 64) - 1
_U64 = np.uint64
_MANTISSA_SHIFT = _U64(11)
_TWO_TO_MINUS_53 = 2.0 ** -53


def _is_seed(value) -> bool:
    return (isinstance(value, (int, np.integer)) and not isinstance(value, bool)
            and 0 <= value <= _MASK64) or (isinstance(value, float) and value.is_integer()
                                           and 0.0 <= value < 2.0 ** 64)


def splitmix64_mix(z: int) -> int:
    """SplitMix64's output function of a 64-bit word (Python ints)."""
    z = ((z ^ (z >> 30)) * SPLITMIX_MUL1) & _MASK64
    z = ((z ^ (z >> 27)) * SPLITMIX_MUL2) & _MASK64
    return z ^ (z >> 31)


def stream_start(seed: int) -> int:
    """The stream's initial SplitMix64 state for a seed."""
    return splitmix64_mix((int(seed) + SPLITMIX_GAMMA) & _MASK64)


def stream_words(state0: int, first: int, count: int) -> np.ndarray:
    """Words ``first .. first + count - 1`` of the stream started at ``state0`` (uint64).

    numpy's uint64 arrays wrap mod 2^64 without a warning (only its scalars warn), so
    every operation here is on arrays.
    """
    steps = np.arange(count, dtype=_U64) + _U64((first + 1) & _MASK64)
    z = _U64(state0) + steps * _U64(SPLITMIX_GAMMA)
    z = (z ^ (z >> _U64(30))) * _U64(SPLITMIX_MUL1)
    z = (z ^ (z >> _U64(27))) * _U64(SPLITMIX_MUL2)
    return z ^ (z >> _U64(31))
