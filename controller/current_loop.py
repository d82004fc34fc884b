"""Inner current loop of the voltage output stage: design, discrete PI, output stage.

In voltage output the sliding law's torque demand becomes a current reference
i_ref = τ_demand / (η N k_t) for a PI current loop with back-EMF feed-forward,

    V = sat(kp e + x + k_e N ω, ±V_max),  e = i_ref - i,  x⁺ = x + ki T e

(ω the measured joint speed). The feed-forward cancels the back-EMF, so the loop sees the
armature alone, P(s) = 1 / (L s + R). Sampled at T with the voltage held (zero-order hold),
P(z) = (1 - a) / (R (z - a)), a = exp(-T R / L). The design puts the PI zero on the plant
pole (ki T = kp (1 - a)), leaving the loop

    L(z) = g z^-d / (z - 1),   g = kp (1 - a) / R

(d samples of transport delay between the current sample and the voltage reaching the
motor), a discrete integrator whose crossover is at the bandwidth target ωc where
g = 2 sin(ωc T / 2); its phase margin is 90° - (d + 1/2) ωc T. :func:`design_current_loop`
builds L(z) with python-control and measures crossover and margins with
``control.margin`` (they are what the report prints).

Anti-windup by conditional integration (clamping): while the voltage is saturated, the
integrator is frozen if the error would drive it further into the saturation.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

from ..plant.actuators.motor import MOTOR_PARAMETERS
from ..plant.checks import positive
from ..plant.parameters import Parameter, with_prefix

# python-control (with scipy) is imported by the functions that use it: importing it takes
# ~1.5 s, which every process using the controller paid, although only the voltage output
# designs a current loop.




class CurrentLoopDesign(NamedTuple):
    """Gains and measured loop properties of a current-loop design."""

    kp: float
    """Proportional gain, V/A."""
    ki: float
    """Integral gain, V/(A·s)."""
    sample_time: float
    """Sample period T, s."""
    delay_samples: int
    """Transport delay d in the loop, samples."""
    bandwidth_target: float
    """Requested crossover ωc, rad/s."""
    crossover: float
    """Measured gain crossover of the discrete loop, rad/s."""
    phase_margin: float
    """Measured phase margin, degrees."""
    gain_margin: float
    """Measured gain margin, absolute (inf if none)."""
    phase_crossover: float
    """Frequency of the gain margin, rad/s (nan if none)."""


def current_loop_tf(resistance, inductance, sample_time, kp, ki, delay_samples=0):
    """The discrete open loop PI(z) P(z) z^-d as a python-control transfer function.

    Parameters
    ----------
    resistance, inductance : float
        Armature R (Ohm) and L (H), > 0.
    sample_time : float
        T (s), > 0.
    kp, ki : float
        PI gains (V/A, V/(A·s)).
    delay_samples : int
        Transport delay d (samples), >= 0.
    """
    import control

    armature = control.tf([1.0], [inductance, resistance])
    plant = control.sample_system(armature, sample_time, method="zoh")
    pi = control.tf([kp, ki * sample_time - kp], [1.0, -1.0], sample_time)
    delay = control.tf([1.0], [1.0] + [0.0] * delay_samples, sample_time)
    return pi * plant * delay


def design_current_loop(resistance, inductance, sample_time, bandwidth,
                        delay_samples=0) -> CurrentLoopDesign:
    """PI gains for a crossover at ``bandwidth``, and the loop's measured margins.

    Parameters
    ----------
    resistance, inductance : float
        Armature R (Ohm) and L (H), > 0.
    sample_time : float
        Sample period T (s), > 0.
    bandwidth : float
        Crossover target ωc (rad/s), > 0 and below the Nyquist frequency π/T.
    delay_samples : int, optional
        Transport delay d (samples), >= 0.

    Returns
    -------
    CurrentLoopDesign

    Raises
    ------
    ValueError
        Naming a non-positive parameter, or ``bandwidth`` at or above π/T.
    """
    import control

    R = positive("resistance", resistance)
    L = positive("inductance", inductance)
    T = positive("sample_time", sample_time)
    wc = positive("bandwidth", bandwidth)
    if not wc * T < math.pi:
        raise ValueError(f"bandwidth = {wc!r} rad/s must be below the Nyquist frequency "
                         f"pi / sample_time = {math.pi / T!r} rad/s")
    if not (isinstance(delay_samples, int) and delay_samples >= 0):
        raise ValueError(f"delay_samples = {delay_samples!r} must be an integer >= 0")
    one_minus_a = -math.expm1(-T * R / L)
    loop_gain = 2.0 * math.sin(0.5 * wc * T)
    kp = loop_gain * R / one_minus_a
    ki = kp * one_minus_a / T
    # minreal removes the cancelled pole-zero pair, which otherwise gives margin()
    # spurious numerical phase crossings.
    loop = control.minreal(current_loop_tf(R, L, T, kp, ki, delay_samples), verbose=False)
    # margin() evaluates the loop at ω = 0, on the integrator's pole z = 1, and
    # python-control turns numpy's division warning on for it.
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "divide by zero", RuntimeWarning)
        warnings.filterwarnings("ignore", "invalid value", RuntimeWarning)
        _gm, pm, _w_pc, w_gc = control.margin(loop)
        gm, w_pc = _gain_margin(loop, T)
    return CurrentLoopDesign(kp, ki, T, delay_samples, wc, float(w_gc), float(pm), gm, w_pc)


def _gain_margin(loop, sample_time):
    """Smallest gain margin over the phase crossovers in (0, π/T], and its frequency.

    ``control.stability_margins`` reports a spurious crossover at ω = 0 for a discrete
    integrator and misses one exactly at the Nyquist frequency (where g / (z - 1) is real
    and negative); both are handled here.
    """
    import control

    gms, _pms, _sms, w_pcs, _w_gcs, _w_sms = control.stability_margins(loop, returnall=True)
    candidates = [(float(g), float(w)) for g, w in zip(gms, w_pcs) if w > 0.0]
    nyquist = complex(loop(-1.0))
    if nyquist.real < 0.0 and abs(nyquist.imag) <= 1e-9 * abs(nyquist):
        candidates.append((1.0 / abs(nyquist), math.pi / sample_time))
    return min(candidates) if candidates else (math.inf, math.nan)


class CurrentLoop:
    """Discrete PI current controller with back-EMF feed-forward and anti-windup.

    Parameters
    ----------
    kp, ki : float
        Gains (V/A, V/(A·s)), e.g. from :func:`design_current_loop`; >= 0, kp > 0.
    back_emf_per_joint_speed : float
        k_e N (V·s/rad), >= 0.
    voltage_max : float
        Supply limit (V), > 0.
    current_max : float
        Limit of the current reference (A), > 0.
    """

    def __init__(self, kp, ki, back_emf_per_joint_speed, voltage_max, current_max):
        self.kp = positive("kp", kp)
        self.ki = float(ki)
        if not (math.isfinite(self.ki) and self.ki >= 0.0):
            raise ValueError(f"ki = {ki!r} must be finite and >= 0")
        self.back_emf_per_joint_speed = float(back_emf_per_joint_speed)
        if not (math.isfinite(self.back_emf_per_joint_speed)
                and self.back_emf_per_joint_speed >= 0.0):
            raise ValueError(f"back_emf_per_joint_speed = {back_emf_per_joint_speed!r} "
                             "must be finite and >= 0")
        self.voltage_max = positive("voltage_max", voltage_max)
        self.current_max = positive("current_max", current_max)
        self.integral = 0.0
        self.saturated = False

    def step(self, dt, current_ref, current, omega):
        """One sample: the terminal voltage (V) held over the next ``dt`` s.

        Parameters
        ----------
        dt : float
            Sample period (s), > 0.
        current_ref : float
            Current reference (A); limited to ±current_max.
        current : float
            Measured motor current (A).
        omega : float
            Measured joint speed (rad/s).
        """
        if not math.isfinite(current_ref + current + omega):
            for name, value in (("current_ref", current_ref), ("current", current),
                                ("omega", omega)):
                if not math.isfinite(value):
                    raise ValueError(f"current loop: {name} = {value!r} is not finite")
        i_max, v_max = self.current_max, self.voltage_max
        error = max(-i_max, min(i_max, current_ref)) - current
        unsaturated = (self.kp * error + self.integral
                       + self.back_emf_per_joint_speed * omega)
        voltage = max(-v_max, min(v_max, unsaturated))
        self.saturated = voltage != unsaturated
        # Clamping: no integration that would deepen the saturation.
        if not (self.saturated and error * unsaturated > 0.0):
            self.integral += self.ki * dt * error
        return voltage

    def get_state(self):
        """The integrator and the saturation flag, JSON-serialisable."""
        return {"integral": self.integral, "saturated": self.saturated}

    def set_state(self, state):
        """Restore a state from :meth:`get_state`."""
        self.integral = float(state["integral"])
        self.saturated = bool(state["saturated"])


class VoltageOutputStage:
    """Torque demand -> current reference -> PI current loop -> terminal voltage.

    The controller's voltage output: i_ref = τ_demand / (η N k_t), then :class:`CurrentLoop`
    with gains from :func:`design_current_loop` for the sample period actually used
    (designed on the first sample of each period, so a finer step keeps the bandwidth).

    Parameters
    ----------
    resistance, inductance : float
        Nominal armature R (Ohm), L (H), > 0.
    torque_constant, back_emf_constant : float
        Nominal k_t (N·m/A), k_e (V·s/rad), > 0.
    gear_ratio, gear_efficiency : float
        N (> 0) and η (in (0, 1]).
    voltage_max, current_max : float
        Supply voltage (V) and current-reference limit (A), > 0.
    bandwidth : float
        Crossover target of the current loop (rad/s), > 0.
    delay_samples : int, optional
        Samples of delay between the current sample and the voltage reaching the motor
        (0 in a Gauss-Seidel controller -> actuator -> plant co-simulation).
    """

    def __init__(self, resistance, inductance, torque_constant, back_emf_constant,
                 gear_ratio, gear_efficiency, voltage_max, current_max, bandwidth,
                 delay_samples=0):
        self.resistance = positive("motor_resistance", resistance)
        self.inductance = positive("motor_inductance", inductance)
        torque_constant = positive("motor_torque_constant", torque_constant)
        back_emf_constant = positive("motor_back_emf_constant", back_emf_constant)
        gear_ratio = positive("motor_gear_ratio", gear_ratio)
        gear_efficiency = positive("motor_gear_efficiency", gear_efficiency)
        if gear_efficiency > 1.0:
            raise ValueError(f"motor_gear_efficiency = {gear_efficiency!r} must be <= 1")
        self.torque_per_ampere = gear_efficiency * gear_ratio * torque_constant
        self.bandwidth = positive("current_loop_bandwidth", bandwidth)
        self.delay_samples = delay_samples
        self.loop = CurrentLoop(1.0, 0.0, back_emf_constant * gear_ratio,
                                positive("motor_voltage_max", voltage_max),
                                positive("motor_current_max", current_max))
        self.design = None

    @classmethod
    def from_values(cls, values) -> "VoltageOutputStage":
        """The stage built from :data:`OUTPUT_STAGE_PARAMETERS` values, by name."""
        return cls(*(values[f"motor_{name}"] for name in STAGE_MOTOR_NAMES),
                   bandwidth=values["current_loop_bandwidth"])

    def design_for(self, dt) -> CurrentLoopDesign:
        """The current-loop design for a sample period ``dt`` (s)."""
        return design_current_loop(self.resistance, self.inductance, dt, self.bandwidth,
                                   self.delay_samples)

    def step(self, dt, tau_demand, current, omega):
        """One sample: the voltage (V) held over ``dt`` for a torque demand (N·m), the
        measured current (A) and joint speed (rad/s)."""
        # Callers that pass t_{k+1} - t_k vary dt in its last bits; redesign only when the
        # sample period really changes.
        if self.design is None or not math.isclose(self.design.sample_time, dt, rel_tol=1e-9):
            self.design = self.design_for(dt)
            self.loop.kp, self.loop.ki = self.design.kp, self.design.ki
        return self.loop.step(dt, tau_demand / self.torque_per_ampere, current, omega)

    def feed_forward(self, omega):
        """The voltage (V) before any sample: integral plus back-EMF feed-forward."""
        loop = self.loop
        return max(-loop.voltage_max, min(loop.voltage_max, loop.integral
                                          + loop.back_emf_per_joint_speed * omega))

    def get_state(self):
        """The current loop's state and the sample period its gains were designed for (the
        gains are recomputed from it: a restored stage then continues exactly, even when
        the next period differs from it in the last bits)."""
        designed = self.design.sample_time if self.design is not None else None
        return {**self.loop.get_state(), "design_sample_time": designed}

    def set_state(self, state):
        """Restore a state from :meth:`get_state`."""
        self.loop.set_state(state)
        designed = state.get("design_sample_time")
        if designed is None:
            self.design = None
        elif self.design is None or self.design.sample_time != designed:
            self.design = self.design_for(designed)
            self.loop.kp, self.loop.ki = self.design.kp, self.design.ki


# The nominal motor constants the voltage output's current loop needs, in the order of
# VoltageOutputStage's arguments.
STAGE_MOTOR_NAMES = ("resistance", "inductance", "torque_constant", "back_emf_constant",
                     "gear_ratio", "gear_efficiency", "voltage_max", "current_max")
OUTPUT_STAGE_PARAMETERS = (
    *with_prefix(sorted((p for p in MOTOR_PARAMETERS if p.name in STAGE_MOTOR_NAMES),
                        key=lambda p: STAGE_MOTOR_NAMES.index(p.name)),
                 "motor_", "voltage output: nominal "),
    Parameter.positive("current_loop_bandwidth", 2 * math.pi * 100.0, "rad/s",
                       "voltage output: crossover target of the current loop"),
)
"""The declared parameters of the voltage output stage (:meth:`VoltageOutputStage.from_values`)."""
