"""Sliding-mode control laws for one controlled joint (paper sections 3 and 4).

For the controlled joint, q̈ = f + b τ1 + d, with the nominal model (f̂, b̂). With
e = q - q_ref and the sliding variable S = ė + λ e (eq. 3.5), every law here is

    τ1 = b̂⁻¹ (-f̂ + q̈_ref - λ ė - r(S))

and differs only in the reaching term r(S):

=====================  ==========================  ===========================
law                    r(S)                         paper
=====================  ==========================  ===========================
``csmc``               K sgn S                      eq. 3.8
``boundary_layer``     K sat(S / φ)                 (textbook baseline)
``afsc``               d̂(S) + k sgn S, d̂ = θᵀφ(S)   eq. 4.15, θ̇ = γ S φ(S)
=====================  ==========================  ===========================

With the nominal model exact, Ṡ = d - r(S): a positive S makes the law push Ṡ negative
whatever the sign of b̂ (b̂ < 0 for link 3 with joint 2 locked).

The torque is saturated at ``tau_max``. The AFSC adaptation is integrated at the sample
rate: the controller holds S over the sample (zero-order hold), and with S held the
integrand γ S φ(S) is constant, so one explicit-Euler step θ += γ dt S φ(S) is the exact
integral of eq. 4.15.2 over the sample; d̂ for the sample uses θ from its start (causal).
Anti-windup (conditional integration): while the torque is saturated, the adaptation is
frozen if it would deepen the saturation, i.e. if the change it makes to d̂ (sign of S)
moves the unsaturated torque further beyond the limit (sign(τ_unsat) S b̂ < 0).
"""

from __future__ import annotations

import math
import operator
from typing import NamedTuple

from .fuzzy import SET_LABELS, FuzzySystem, ordered_sum
from ..plant.parameters import Parameter, checked, indexed

# The paper's initial output centres θ̂0 (section 5), in ascending order NL N Z P PL.
PAPER_THETA0 = (-0.3003, -0.3721, -0.0887, 1.3105, 7.2130)
# The paper's adaptation constant (its "λ = 0.07" of eq. 4.15.2), here gamma.
PAPER_GAMMA = 0.07
# Input sets on S of the controller's defaults (the paper does not give them).
DEFAULT_MF_CENTERS = (-1.5, -0.75, 0.0, 0.75, 1.5)
DEFAULT_MF_WIDTHS = (0.375,) * 5

SLOPE = Parameter.positive("lambda_s", 2.0, "1/s",
                           "sliding surface slope, S = de/dt + lambda_s e")
TORQUE_LIMIT = Parameter.positive("tau_max", 50.0, "N.m", "joint-1 torque limit")
SWITCHING_GAIN = Parameter.positive("K", 1.0, "rad/s2",
                                    "switching gain of CSMC and boundary-layer SMC")
LAYER_THICKNESS = Parameter.positive("phi", 0.1, "rad/s", "boundary-layer thickness in S")
ADAPTATION_RATE = Parameter.positive("gamma", PAPER_GAMMA, "1/s2",
                 "AFSC adaptation constant, dtheta/dt = gamma S phi(S)")
ROBUST_GAIN = Parameter.non_negative("k_robust", 0.0, "rad/s2",
                                     "AFSC switching gain k (paper: 0 allowed)")
THETA0 = indexed(Parameter.finite, "theta0", PAPER_THETA0, "rad/s2",
                 "initial output centre {label} of the fuzzy system", SET_LABELS)
MF_CENTERS = indexed(Parameter.finite, "mf_center", DEFAULT_MF_CENTERS, "rad/s",
                     "centre of input set {label} (Gaussian) on S", SET_LABELS)
MF_WIDTHS = indexed(Parameter.positive, "mf_width", DEFAULT_MF_WIDTHS, "rad/s",
                    "standard deviation of input set {label}", SET_LABELS)


def sgn(x):
    """Sign function of eq. 3.8.1 (0 at 0)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


def sat(x):
    """Unit saturation: x clipped to [-1, 1]."""
    if x > 1.0:
        return 1.0
    if x < -1.0:
        return -1.0
    return x






class LawOutput(NamedTuple):
    """Result of one sample of a sliding law."""

    S: float
    """Sliding variable, rad/s."""
    d_hat: float
    """Fuzzy disturbance estimate, rad/s² (0 for the non-adaptive laws)."""
    tau: float
    """Torque demand after saturation, N·m."""
    saturated: bool
    """Whether the saturation was active."""


class SlidingLaw:
    """Common part of the sliding laws: surface, equivalent control, saturation.

    Parameters
    ----------
    lambda_s : float
        Slope λ of the sliding surface S = ė + λ e, 1/s (> 0).
    tau_max : float, optional
        Torque limit, N·m (> 0; ``math.inf`` for none).
    """

    name = ""
    """The law's key in :data:`LAWS` (the ``law`` parameter's meaning)."""
    label = ""
    """Its name in reports."""
    parameters = (SLOPE, TORQUE_LIMIT)
    """The declared parameters the law is built from (:meth:`from_values`)."""

    def __init__(self, lambda_s, tau_max=math.inf):
        self.lambda_s = SLOPE.check(lambda_s)
        tau_max = float(tau_max)
        if not tau_max > 0.0:
            raise ValueError(f"tau_max = {tau_max!r} must be > 0")
        self.tau_max = tau_max

    @classmethod
    def from_values(cls, values):
        """The law built from its declared parameters' values, by name."""
        return cls(**{p.name: values[p.name] for p in cls.parameters})

    def surface(self, e, ed):
        """Sliding variable S = ė + λ e (eq. 3.5), rad/s."""
        return ed + self.lambda_s * e

    def reaching_term(self, s):
        """Reaching term r(S) and the disturbance estimate it contains, (r, d̂)."""
        raise NotImplementedError

    def control(self, e, ed, qdd_ref, f_hat, b_hat, dt):
        """One sample of the law.

        Parameters
        ----------
        e, ed : float
            Tracking error (rad) and its rate (rad/s), e = q - q_ref.
        qdd_ref : float
            Reference acceleration, rad/s².
        f_hat, b_hat : float
            Nominal model q̈ = f̂ + b̂ τ1 (rad/s², rad/s²/(N·m)); b̂ must be away from 0
            (the caller's singularity guard).
        dt : float
            Sample period, s (the adaptation integrates over it).

        Returns
        -------
        LawOutput
        """
        s = ed + self.lambda_s * e
        r, d_hat = self.reaching_term(s)
        tau = (-f_hat + qdd_ref - self.lambda_s * ed - r) / b_hat
        tau_max = self.tau_max
        saturated = tau > tau_max or tau < -tau_max
        self.adapt(s, dt, saturated and (tau * s * b_hat < 0.0))
        if saturated:
            tau = tau_max if tau > 0.0 else -tau_max
        return LawOutput(s, d_hat, tau, saturated)

    def hold(self, e, ed):
        """Sliding variable and estimate while the output is held (no adaptation)."""
        s = ed + self.lambda_s * e
        return s, self.reaching_term(s)[1]

    def adapt(self, s, dt, deepens_saturation):
        """Advance the adaptive state over one sample; the base laws have none."""

    def reset(self):
        """Return the adaptive state to its initial value; the base laws have none."""

    def get_state(self):
        """Hidden state as a JSON-serialisable dict."""
        return {}

    def set_state(self, state):
        """Restore the hidden state saved by :meth:`get_state`."""


class ConventionalSMC(SlidingLaw):
    """Conventional sliding-mode control, r(S) = K sgn S (eq. 3.8).

    Parameters
    ----------
    lambda_s : float
        Sliding surface slope, 1/s.
    K : float
        Switching gain, rad/s² (> 0).
    tau_max : float, optional
        Torque limit, N·m.
    """

    name = "csmc"
    label = "CSMC"
    parameters = (*SlidingLaw.parameters, SWITCHING_GAIN)

    def __init__(self, lambda_s, K, tau_max=math.inf):
        super().__init__(lambda_s, tau_max)
        self.K = SWITCHING_GAIN.check(K)

    def reaching_term(self, s):
        return self.K * sgn(s), 0.0


class BoundaryLayerSMC(SlidingLaw):
    """Sliding-mode control with a boundary layer, r(S) = K sat(S / φ).

    Inside the layer |S| < φ the law is linear in S (gain K/φ), which removes the
    chattering of sgn at the price of a tracking error of order φ/λ.

    Parameters
    ----------
    lambda_s : float
        Sliding surface slope, 1/s.
    K : float
        Switching gain, rad/s² (> 0).
    phi : float
        Boundary-layer thickness in S, rad/s (> 0).
    tau_max : float, optional
        Torque limit, N·m.
    """

    name = "boundary_layer"
    label = "boundary-layer SMC"
    parameters = (*SlidingLaw.parameters, SWITCHING_GAIN, LAYER_THICKNESS)

    def __init__(self, lambda_s, K, phi, tau_max=math.inf):
        super().__init__(lambda_s, tau_max)
        self.K = SWITCHING_GAIN.check(K)
        self.phi = LAYER_THICKNESS.check(phi)

    def reaching_term(self, s):
        return self.K * sat(s / self.phi), 0.0


class AdaptiveFuzzySMC(SlidingLaw):
    """Adaptive fuzzy sliding control, r(S) = d̂(S) + k sgn S, d̂ = θᵀφ(S) (eq. 4.15).

    Parameters
    ----------
    lambda_s : float
        Sliding surface slope, 1/s.
    fuzzy : FuzzySystem
        Input sets on S.
    theta0 : sequence of float
        Initial output centres θ̂(0), rad/s², one per input set (ascending NL..PL).
    gamma : float
        Adaptation constant γ of θ̇ = γ S φ(S) (> 0); the paper's value is 0.07.
    k_robust : float, optional
        Switching gain k = ε + η (>= 0; the paper finds k = 0 satisfactory).
    tau_max : float, optional
        Torque limit, N·m.
    """

    name = "afsc"
    label = "AFSC"
    parameters = (*SlidingLaw.parameters, ADAPTATION_RATE, ROBUST_GAIN, *THETA0, *MF_CENTERS,
                  *MF_WIDTHS)

    def __init__(self, lambda_s, fuzzy, theta0, gamma, k_robust=0.0, tau_max=math.inf):
        super().__init__(lambda_s, tau_max)
        theta0 = tuple(float(t) for t in theta0)
        if len(theta0) != fuzzy.size:
            raise ValueError(f"theta0 has {len(theta0)} values, the fuzzy system "
                             f"{fuzzy.size} sets")
        for i, t in enumerate(theta0, start=1):
            if not math.isfinite(t):
                raise ValueError(f"theta0_{i} = {t!r} is not finite")
        self.fuzzy = fuzzy
        self.theta0 = theta0
        self.gamma = ADAPTATION_RATE.check(gamma)
        self.k_robust = ROBUST_GAIN.check(k_robust)
        self.theta = list(theta0)
        self._phi = fuzzy.regressor(0.0)

    def reaching_term(self, s):
        phi = self.fuzzy.regressor(s)
        self._phi = phi
        d_hat = ordered_sum(map(operator.mul, self.theta, phi))
        return d_hat + self.k_robust * sgn(s), d_hat

    def adapt(self, s, dt, deepens_saturation):
        """θ += γ dt S φ(S) (exact under the held S), unless that deepens saturation."""
        if deepens_saturation:
            return
        gain = self.gamma * dt * s
        self.theta = [t + gain * p for t, p in zip(self.theta, self._phi)]

    @classmethod
    def from_values(cls, values):
        fuzzy = FuzzySystem([values[p.name] for p in MF_CENTERS],
                            [values[p.name] for p in MF_WIDTHS])
        return cls(values["lambda_s"], fuzzy, [values[p.name] for p in THETA0],
                   values["gamma"], values["k_robust"], values["tau_max"])

    def reset(self):
        self.theta = list(self.theta0)

    def get_state(self):
        return {"theta": list(self.theta)}

    def set_state(self, state):
        theta = [float(t) for t in state["theta"]]
        if len(theta) != self.fuzzy.size:
            raise ValueError(f"state theta has {len(theta)} values, expected "
                             f"{self.fuzzy.size}")
        self.theta = theta


LAWS = (ConventionalSMC, BoundaryLayerSMC, AdaptiveFuzzySMC)
"""The registered laws; a law's ``law`` code is its index here."""
LAW_NAMES = tuple(law.name for law in LAWS)
LAW = Parameter.choice("law", LAW_NAMES.index("afsc"), LAW_NAMES,
             "sliding law: " + ", ".join(f"{i} {law.label}" for i, law in enumerate(LAWS)))
LAW_PARAMETERS = tuple({p.name: p for law in LAWS for p in law.parameters}.values())
"""Every parameter of every law, once each, in the order the laws declare them."""


def make_law(values):
    """The law ``values["law"]`` (a code or a name of :data:`LAW_NAMES`) built from the
    values of its parameters (missing ones take their defaults).

    Every law's parameters are checked whichever law is chosen, so a bad value is reported
    even while it is unused (a scenario switching law would otherwise meet it later).

    Raises
    ------
    ValueError
        Naming an unknown law, an unknown parameter or an invalid value.
    """
    values = checked((LAW, *LAW_PARAMETERS), values)
    return LAWS[values["law"]].from_values(values)
