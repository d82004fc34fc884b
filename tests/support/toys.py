"""Toy FMUs for the master's tests: small enough to know their exact co-simulated result.

- ``ToyCart``: a rotor, ``m x'' = force + bias`` (inertia m, angle x); the step is exact for a force
  held over the step (the double integrator has a closed-form solution).
- ``ToyPD``: ``u = -kp (x - x_ref) - kd v`` from the inputs at the step's start, held over
  the step (a sampled controller); counts its steps (an Integer output).
- ``ToyFaulty``: raises in ``do_step`` from ``fail_time`` on, returns NaN from
  ``nan_time`` on, or never returns from the step at ``hang_time``.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

from passive_arm.fmus.build import ModelSource, build_fmu

CART = '''
from ..framework import CoreSlave, input, output, parameter


class Cart:
    def __init__(self, m, x0, v0):
        if not m > 0:
            raise ValueError(f"m = {m!r} must be > 0")
        self.m, self.x, self.v = m, x0, v0

    def step(self, force, dt):
        a = force / self.m
        self.x += self.v * dt + 0.5 * a * dt * dt
        self.v += a * dt
        return a


class ToyCart(CoreSlave):
    description = "m x'' = force + bias, exact for a held torque"
    variables = (
        parameter("m", 1.0, "kg.m2", "inertia"),
        parameter("x0", 1.0, "rad", "initial angle"),
        parameter("v0", 0.0, "rad/s", "initial speed"),
        input("force", 0.0, "N.m", "applied torque"),
        input("bias", 0.0, "N.m", "extra torque (events set it)"),
        output("x", "rad", "angle"),
        output("v", "rad/s", "speed"),
        output("bias_seen", "N.m", "bias used by the last step"),
    )

    def create_core(self):
        self.core = Cart(self.m, self.x0, self.v0)
        self.bias_seen = 0.0

    def step_core(self, t, dt):
        self.core.step(self.force + self.bias, dt)
        self.bias_seen = self.bias
        self.update_outputs()

    def update_outputs(self):
        self.x, self.v = self.core.x, self.core.v

    def core_state(self):
        return {"x": self.core.x, "v": self.core.v}

    def restore_core_state(self, state):
        self.core.x, self.core.v = state["x"], state["v"]
'''

PD = '''
from ..framework import CoreSlave, input, output, parameter


class ToyPD(CoreSlave):
    description = "u = -kp (x - x_ref) - kd v, sampled at the step start"
    variables = (
        parameter("kp", 4.0, "1", "angle gain, N.m/rad"),
        parameter("kd", 2.0, "1", "speed gain, N.m.s/rad"),
        parameter("x_ref", 0.0, "rad", "set point"),
        input("x", 0.0, "rad", "angle"),
        input("v", 0.0, "rad/s", "speed"),
        output("u", "N.m", "command"),
        output("steps", None, "number of steps taken (Integer)", start=0, integer=True),
        output("last_t", "s", "start time of the last step"),
    )

    def create_core(self):
        self.core = True
        self.steps, self.last_t = 0, -1.0
        self.update_outputs()

    def step_core(self, t, dt):
        self.steps += 1
        self.last_t = t
        self.update_outputs()

    def update_outputs(self):
        self.u = -self.kp * (self.x - self.x_ref) - self.kd * self.v
'''

FAULTY = '''
import math

from ..framework import CoreSlave, input, output, parameter


class ToyFaulty(CoreSlave):
    description = "y = t; raises from fail_time on, NaN from nan_time on"
    variables = (
        parameter("fail_time", 1e9, "s", "do_step raises from this time on"),
        parameter("nan_time", 1e9, "s", "y is NaN from this time on"),
        parameter("hang_time", 1e9, "s", "the step at this time never ends"),
        input("u", 0.0, "1", "ignored input"),
        output("y", "s", "time at the end of the step"),
    )

    def create_core(self):
        self.core = True
        self.y = 0.0

    def step_core(self, t, dt):
        while t >= self.hang_time - 1e-12:
            pass
        if t >= self.fail_time - 1e-12:
            raise ValueError(f"ToyFaulty: deliberate failure at t = {t:.6g} s")
        self.y = math.nan if t + dt >= self.nan_time - 1e-12 else t + dt

    def update_outputs(self):
        pass
'''

SOURCES = {"toy_cart": CART, "toy_pd": PD, "toy_faulty": FAULTY}


def build_toys(models_dir: Path, fmu_dir: Path) -> dict[str, Path]:
    """Build the toy FMUs into ``fmu_dir``; model identifier -> path."""
    paths = {}
    Path(models_dir).mkdir(parents=True, exist_ok=True)
    for name, source in SOURCES.items():
        module = Path(models_dir) / f"{name}.py"
        module.write_text(textwrap.dedent(source))
        path = build_fmu(ModelSource(module), Path(fmu_dir))
        paths[path.stem] = path
    return paths


def closed_loop_scenario(fmu_dir: Path, scheme="gauss-seidel", step=1e-3, stop_time=1.0,
                         order=("controller", "plant"), **experiment) -> dict:
    """The toy closed loop (ToyPD driving ToyCart) as a resolved scenario dict."""
    return {
        "experiment": {"name": "toy", "stop_time": stop_time, "step": step,
                       "scheme": scheme, "order": list(order), **experiment},
        "components": {
            "controller": {"fmu": str(Path(fmu_dir) / "ToyPD.fmu"),
                           "parameters": {"kp": 4.0, "kd": 2.0}},
            "plant": {"fmu": str(Path(fmu_dir) / "ToyCart.fmu"),
                      "parameters": {"m": 1.0, "x0": 1.0}},
        },
        "connections": ["controller.u -> plant.force", "plant.x -> controller.x",
                        "plant.v -> controller.v"],
    }
