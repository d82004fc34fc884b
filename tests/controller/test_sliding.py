"""Sliding laws: sign conventions, AFSC adaptation (Lyapunov, eq. 4.17), saturation."""

import math

import pytest

from passive_arm.controller.fuzzy import FuzzySystem
from passive_arm.controller.reference import SinusoidReference
from passive_arm.controller.sliding import (LAW, LAW_NAMES, LAW_PARAMETERS, LAWS,
                                            PAPER_THETA0, AdaptiveFuzzySMC,
                                            BoundaryLayerSMC, ConventionalSMC, make_law, sat,
                                            sgn)

FUZZY = FuzzySystem((-1.5, -0.75, 0.0, 0.75, 1.5), (0.375,) * 5)


def _laws(lambda_s=2.0, tau_max=math.inf):
    return [ConventionalSMC(lambda_s, K=1.0, tau_max=tau_max),
            BoundaryLayerSMC(lambda_s, K=1.0, phi=0.1, tau_max=tau_max),
            AdaptiveFuzzySMC(lambda_s, FUZZY, PAPER_THETA0, gamma=0.07, k_robust=0.5,
                             tau_max=tau_max)]


def test_sgn_and_sat():
    assert (sgn(2.0), sgn(-0.1), sgn(0.0)) == (1.0, -1.0, 0.0)
    assert (sat(3.0), sat(-7.0), sat(0.25)) == (1.0, -1.0, 0.25)


@pytest.mark.parametrize("b", [-0.8, 0.3])
@pytest.mark.parametrize("s_sign", [1.0, -1.0])
@pytest.mark.parametrize("law_index", [0, 1, 2])
def test_law_drives_s_towards_zero_for_either_sign_of_b(b, s_sign, law_index):
    law = _laws()[law_index]
    f, qdd_ref = 0.7, -0.4
    e, ed = 0.3 * s_sign, 0.2 * s_sign  # S = ed + 2 e has the sign of s_sign
    out = law.control(e, ed, qdd_ref, f, b, dt=1e-3)
    assert math.copysign(1.0, out.S) == s_sign
    # Exact nominal model, no disturbance: Ṡ = q̈ - q̈_ref + λ ė with q̈ = f + b τ.
    s_dot = f + b * out.tau - qdd_ref + law.lambda_s * ed
    assert s_dot * out.S < 0.0
    if law_index == 0:  # CSMC: exactly Ṡ = -K sgn S
        assert s_dot == pytest.approx(-1.0 * s_sign, rel=1e-12)


def test_afsc_estimate_enters_with_the_paper_sign():
    # u = b̂⁻¹(-f̂ + q̈_ref - λė - d̂ - k sgn S): a larger d̂ lowers b̂ u.
    law = AdaptiveFuzzySMC(2.0, FUZZY, PAPER_THETA0, gamma=0.07)
    out = law.control(0.5, 0.0, 0.0, 0.0, 1.0, dt=1e-3)
    phi = FUZZY.regressor(1.0)
    d_hat = sum(t * p for t, p in zip(PAPER_THETA0, phi))
    assert out.d_hat == pytest.approx(d_hat, rel=1e-14)
    assert out.tau == pytest.approx(-d_hat, rel=1e-14)


def test_adaptation_is_gamma_s_phi_over_the_sample():
    law = AdaptiveFuzzySMC(2.0, FUZZY, PAPER_THETA0, gamma=0.07)
    dt = 1e-3
    out = law.control(0.2, 0.1, 0.0, 0.0, -0.5, dt)
    phi = FUZZY.regressor(out.S)
    expected = [t + 0.07 * dt * out.S * p for t, p in zip(PAPER_THETA0, phi)]
    assert law.theta == pytest.approx(expected, rel=1e-14)
    law.reset()
    assert law.theta == list(PAPER_THETA0)


def _rk4(x, v, acc, h):
    k1x, k1v = v, acc(x, v)
    k2x, k2v = v + 0.5 * h * k1v, acc(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
    k3x, k3v = v + 0.5 * h * k2v, acc(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
    k4x, k4v = v + h * k3v, acc(x + h * k3x, v + h * k3v)
    return (x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x),
            v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v))


def _scalar_closed_loop(b, d, gamma, k_robust, dt, t_end=10.0, substeps=4):
    """AFSC on ẍ = f(x, ẋ) + b u + d, nominal model exact, d a constant disturbance.

    Returns the samples of S and of V = S²/2 + |θ - θ*|² / (2γ), θ* = d (1, ..., 1),
    the constant output centres that represent d exactly (the φ sum to 1).
    """
    law = AdaptiveFuzzySMC(2.0, FUZZY, PAPER_THETA0, gamma=gamma, k_robust=k_robust)
    ref = SinusoidReference(0.5, 1.0)

    def f(x, v):
        return -0.5 * math.sin(x) - 0.2 * v

    x, v = 1.0, 0.0
    s_samples, v_samples = [], []
    for k in range(int(round(t_end / dt))):
        t = k * dt
        q_ref, qd_ref, qdd_ref = ref.evaluate(t)
        theta = list(law.theta)
        out = law.control(x - q_ref, v - qd_ref, qdd_ref, f(x, v), b, dt)
        s_samples.append(out.S)
        v_samples.append(0.5 * out.S ** 2
                         + sum((th - d) ** 2 for th in theta) / (2.0 * gamma))
        for _ in range(substeps):
            x, v = _rk4(x, v, lambda xx, vv: f(xx, vv) + b * out.tau + d, dt / substeps)
    return s_samples, v_samples


@pytest.mark.parametrize("b", [-1.3, 0.6])
def test_lyapunov_function_does_not_increase_and_s_converges(b):
    dt, k_robust = 1e-3, 0.3
    s, v = _scalar_closed_loop(b, d=0.8, gamma=2.0, k_robust=k_robust, dt=dt)
    increases = [v1 - v0 for v0, v1 in zip(v, v[1:])]
    # Continuous time: V̇ = -k|S| <= 0. Sampled with a zero-order hold, the held torque
    # misses the change of f, q̈_ref and λė within the 1 ms sample, an O(dt²) effect per
    # sample: measured 1.6e-7 at most (V(0) = 12.3). Tolerance 1e-6, where a sign error
    # in the adaptation would give increases of order γ dt S² ~ 5e-3.
    assert max(increases) < 1e-6
    # Over the run V falls by k ∫|S| dt (measured 0.2275 against 0.2295).
    assert v[0] - v[-1] == pytest.approx(k_robust * dt * sum(map(abs, s)), rel=0.02)
    assert abs(s[0]) > 1.0
    # Last second: |S| within the k dt band of the sampled switching (measured 5.6e-4).
    assert max(abs(x) for x in s[-1000:]) < 2e-3


def test_paper_k_zero_conserves_v_and_still_reaches_the_surface():
    # k = 0 (the paper's choice): V̇ = 0 in continuous time, so V stays (measured
    # 12.3154 -> 12.3172 over 10 s, the sampling effect), and S still goes to 0 because
    # the ascending output centres make d̂(S) an increasing function of S (measured
    # |S| <= 3.6e-4 over the last second).
    s, v = _scalar_closed_loop(-1.3, d=0.8, gamma=2.0, k_robust=0.0, dt=1e-3)
    assert max(v) - v[0] < 1e-3 * v[0]
    assert min(v) > v[0] - 1e-3 * v[0]
    assert max(abs(x) for x in s[-1000:]) < 1e-3


def test_lyapunov_increase_is_sampling_round_off():
    # Halving the sample period shrinks the largest per-sample increase of V about 4x
    # (measured 6.3e-7 -> 1.6e-7: O(dt²) per sample), so the increase is a sampling
    # effect, not a property of the continuous-time law.
    worst = []
    for dt in (2e-3, 1e-3):
        _, v = _scalar_closed_loop(-1.3, d=0.8, gamma=2.0, k_robust=0.3, dt=dt, t_end=4.0)
        worst.append(max(max(v1 - v0 for v0, v1 in zip(v, v[1:])), 1e-15))
    assert worst[1] < 0.35 * worst[0]


def test_saturation_limits_the_torque():
    for law in _laws(tau_max=2.0):
        out = law.control(10.0, 5.0, 0.0, 0.0, -0.1, dt=1e-3)
        assert out.saturated
        assert abs(out.tau) == 2.0
        out = law.control(0.0, 0.0, 0.0, 0.0, -0.1, dt=1e-3)
        assert not out.saturated


def test_anti_windup_freezes_adaptation_that_deepens_saturation():
    # b̂ < 0 and S > 0: τ_unsat = -(... + d̂)/|b̂|... with a large positive error the
    # demand saturates; the adaptation raises d̂ (S > 0), which makes τ larger still in
    # magnitude along the saturated direction, so θ stays frozen.
    law = AdaptiveFuzzySMC(2.0, FUZZY, PAPER_THETA0, gamma=1.0, tau_max=1.0)
    out = law.control(1.0, 0.0, 0.0, 0.0, 0.5, dt=1e-3)
    assert out.saturated and out.tau == -1.0 and out.S > 0
    assert law.theta == list(PAPER_THETA0)
    # Saturated the other way (a large -f̂ drives τ positive) while S > 0: the adaptation
    # lowers τ, i.e. out of saturation, so it proceeds.
    out = law.control(1.0, 0.0, 0.0, -100.0, 0.5, dt=1e-3)
    assert out.saturated and out.tau == 1.0
    assert law.theta != list(PAPER_THETA0)
    assert sum(law.theta) > sum(PAPER_THETA0)


def test_state_round_trip():
    law = AdaptiveFuzzySMC(2.0, FUZZY, PAPER_THETA0, gamma=1.0)
    law.control(0.4, 0.1, 0.0, 0.0, 0.5, dt=1e-3)
    state = law.get_state()
    theta = list(law.theta)
    law.control(0.4, 0.1, 0.0, 0.0, 0.5, dt=1e-3)
    law.set_state(state)
    assert law.theta == theta


@pytest.mark.parametrize("values, name", [
    (dict(law="afsc", lambda_s=0.0), "lambda_s"),
    (dict(law="afsc", lambda_s=-1.0), "lambda_s"),
    (dict(law="afsc", lambda_s=2.0, gamma=0.0), "gamma"),
    (dict(law="csmc", lambda_s=2.0, gamma=-0.07), "gamma"),
    (dict(law="csmc", lambda_s=2.0, K=0.0), "K"),
    (dict(law="boundary_layer", lambda_s=2.0, phi=-1.0), "phi"),
    (dict(law="afsc", lambda_s=2.0, k_robust=-0.1), "k_robust"),
    (dict(law="afsc", lambda_s=2.0, theta0_2=math.nan), "theta0_2"),
    (dict(law="pid", lambda_s=2.0), "law"),
    (dict(law="csmc", lambda_s=2.0, tau_max=0.0), "tau_max"),
    (dict(law="csmc", lambda_s=math.nan), "lambda_s"),
])
def test_bad_parameters_are_rejected_by_name(values, name):
    with pytest.raises(ValueError, match=name):
        make_law(values)


def test_the_law_enumeration_and_parameters_are_derived_from_the_registered_laws():
    assert LAW_NAMES == tuple(law.name for law in LAWS) == ("csmc", "boundary_layer",
                                                            "afsc")
    assert LAW.description == "sliding law: 0 CSMC, 1 boundary-layer SMC, 2 AFSC"
    names = [p.name for p in LAW_PARAMETERS]
    assert len(names) == len(set(names))
    for law in LAWS:
        assert {p.name for p in law.parameters} <= set(names)
        built = make_law({"law": law.name})
        assert type(built) is law
