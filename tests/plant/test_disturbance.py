"""The random torque's stream (SplitMix64 words, Box-Muller normals; plant.disturbance):
the formula's values, its statistics, seeds, and the (seed, index) state."""

import json
import math

import numpy as np
import pytest

from passive_arm.plant.disturbance import RANDOM_BATCH, RandomTorque

MASK = (1 << 64) - 1
GAMMA = 0x9E3779B97F4A7C15


def mix(z):
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def reference_draw(seed, k, std=1.0):
    """Draw k of a seed's stream from the documented formula, in Python ints: a SplitMix64
    generator started at mix(seed + gamma), stepped 2k + 1 and 2k + 2 times."""
    state = mix((seed + GAMMA) & MASK)
    w1 = mix((state + (2 * k + 1) * GAMMA) & MASK)
    w2 = mix((state + (2 * k + 2) * GAMMA) & MASK)
    u1 = ((w1 >> 11) + 0.5) * 2.0 ** -53
    u2 = (w2 >> 11) * 2.0 ** -53
    return std * (math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2))


def draws(source, n):
    return [source.draw() for _ in range(n)]


def test_first_words_are_splitmix64s():
    """The generator is SplitMix64: the published first output of seed 0 (state 0 stepped
    once) is 0xE220A8397B1DCDAF; ours starts at its first output."""
    assert mix(GAMMA) == 0xE220A8397B1DCDAF


@pytest.mark.parametrize("seed", [0, 1, 7, 2**31 - 1, 2**64 - 1])
def test_draws_are_the_documented_formula(seed):
    source = RandomTorque(0.3, seed)
    n = 2 * RANDOM_BATCH + 5  # across batch boundaries
    assert draws(source, n) == [reference_draw(seed, k, 0.3) for k in range(n)]


def test_known_values():
    """Pinned: a change of the stream shows here (and changes every disturbed result)."""
    assert draws(RandomTorque(1.0, 0), 2) == [-0.2788749225862045, -0.7642228620191814]
    assert RandomTorque(1.0, 2**31 - 1).draw() == 2.2643924729306266


def test_statistics_of_many_draws_are_the_standard_normals():
    x = np.array(draws(RandomTorque(1.0, 11), 200_000))
    # Standard errors: mean 0.0022, std 0.0016, fraction beyond 2 sigma 0.00047.
    assert abs(x.mean()) < 0.01
    assert abs(x.std() - 1.0) < 0.008
    assert abs(np.mean(np.abs(x) > 2.0) - 0.0455) < 0.002
    assert abs(np.mean(x**4) - 3.0) < 0.05
    assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < 0.01  # successive draws independent


def test_std_scales_the_same_draws():
    assert draws(RandomTorque(2.5, 4), 300) == [2.5 * v for v in draws(RandomTorque(1.0, 4),
                                                                         300)]


def test_seeds_reproduce_and_nearby_seeds_decorrelate():
    assert draws(RandomTorque(1.0, 3), 1000) == draws(RandomTorque(1.0, 3), 1000)
    streams = np.array([draws(RandomTorque(1.0, seed), 20_000) for seed in (0, 1, 2)])
    for a, b in ((0, 1), (1, 2), (0, 2)):
        assert abs(np.corrcoef(streams[a], streams[b])[0, 1]) < 0.03


def test_state_is_seed_and_index_and_round_trips():
    source = RandomTorque(0.5, 9)
    draws(source, 300)
    state = json.loads(json.dumps(source.get_state()))
    assert state == {"seed": 9, "index": 300}
    continuation = draws(source, 600)
    other = RandomTorque(0.5, 1)  # a state carries its own stream's seed
    other.set_state(state)
    assert draws(other, 600) == continuation
    other.reset()
    assert other.draw() == reference_draw(1, 0, 0.5)
    far = RandomTorque(1.0, 5)
    far.set_state({"seed": 5, "index": 10**12})
    assert far.draw() == reference_draw(5, 10**12)


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, math.nan])
def test_bad_seed_names_the_parameter(seed):
    with pytest.raises(ValueError, match=r"\bdisturbance_seed = "):
        RandomTorque(1.0, seed)


@pytest.mark.parametrize("state", [{"seed": -1, "index": 0}, {"seed": 0, "index": -5},
                                   {"seed": 0, "index": 0.5}])
def test_bad_state_is_refused(state):
    with pytest.raises(ValueError, match="rng"):
        RandomTorque(1.0, 0).set_state(state)
