"""PassiveArm FMU: the three-link passive arm with brakes (plant.simulator)."""

import math

from pythonfmu import DefaultExperiment

from ..framework import CoreSlave, input_variables, output, parameter_variables
from ...plant.arm import ARM_PARAMETERS, ArmParameters
from ...plant.parameters import Parameter as P
from ...plant.simulator import PassiveArmSimulator

INITIAL_STATE = (
    P.finite("q1_0", 0.0, "rad", "initial angle of link 1 (absolute)"),
    P.finite("q2_0", 0.0, "rad", "initial angle of joint 2 (relative)"),
    P.finite("q3_0", 0.0, "rad", "initial angle of joint 3 (relative)"),
    P.finite("qd1_0", 0.0, "rad/s", "initial speed of joint 1"),
    P.finite("qd2_0", 0.0, "rad/s", "initial speed of joint 2"),
    P.finite("qd3_0", 0.0, "rad/s", "initial speed of joint 3"),
)
# The disturbance stream takes any seed in [0, 2^64); an FMI Integer holds up to 2^31 - 1.
SEED = P.whole_number("disturbance_seed", 0, "seed of the random torque", 0, 2**31 - 1)


class PassiveArm(CoreSlave):
    description = ("Three-link planar passive arm of the paper (massless links, point masses "
                   "at joints 2, 3 and the tip), actuated at joint 1, brakes with stick-slip "
                   "at joints 2 and 3, RK4 inside each step")
    # 2 s of joint 2 braked and link 3 swung through the coupling by the input's 2 N·m.
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=0.01)
    variables = (
        *parameter_variables(ARM_PARAMETERS),
        *parameter_variables(INITIAL_STATE),
        *parameter_variables((
            P.non_negative("brake2_capacity", 0.0, "N.m", "holding torque of brake 2 at "
                           "command 1; 0: ideal brake that never slips"),
            P.non_negative("brake3_capacity", 0.0, "N.m", "holding torque of brake 3 at "
                           "command 1; 0: ideal brake that never slips"),
            P.finite("f_uncertainty", 0.0, "1", "c scaled by 1 + f_uncertainty "
                     "sin(2 pi t / uncertainty_period) (eq. 5.2)"),
            P.finite("b_uncertainty", 0.0, "1", "tau1 scaled by 1 + b_uncertainty "
                     "sin(2 pi t / uncertainty_period) (eq. 5.3)"),
            P.positive("uncertainty_period", 3.0, "s", "period of the uncertainty sinusoid"),
            P.non_negative("friction_viscous", 0.0, "N.m.s/rad",
                           "viscous friction on every joint"),
            P.non_negative("friction_coulomb", 0.0, "N.m", "Coulomb friction on every joint "
                           "(smoothed: tanh(qd / friction_smoothing_speed))"),
            P.positive("friction_smoothing_speed", 0.01, "rad/s",
                       "speed over which the Coulomb friction changes sign"),
            P.non_negative("disturbance_std", 0.0, "N.m", "standard deviation of the random "
                           "torque on joint 1, one normal draw per internal step"),
            SEED,
            P.non_negative("hf_disturbance_amplitude", 0.0, "N.m",
                           "amplitude of the sinusoidal torque on joint 1"),
            P.positive("hf_disturbance_frequency", 25.0, "Hz",
                       "frequency of the sinusoidal torque on joint 1"),
            P.positive("internal_step", 1e-3, "s", "RK4 step, <= the communication step"),
        )),
        *input_variables((
            P.finite("tau1", 2.0, "N.m", "actuator torque at joint 1"),
            P.bounded("brake2", 1.0, "1", "brake 2 command, 0 released .. 1 engaged", 0, 1),
            P.bounded("brake3", 0.0, "1", "brake 3 command, 0 released .. 1 engaged", 0, 1),
            P.non_negative("payload_mass", 0.0, "kg",
                           "payload added to the end-effector mass m3"),
        )),
        output("q1", "rad", "angle of link 1 (absolute)"),
        output("q2", "rad", "angle of joint 2 (relative)"),
        output("q3", "rad", "angle of joint 3 (relative)"),
        output("qd1", "rad/s", "speed of joint 1"),
        output("qd2", "rad/s", "speed of joint 2"),
        output("qd3", "rad/s", "speed of joint 3"),
        output("qdd1", "rad/s2", "acceleration of joint 1 at the end of the step"),
        output("qdd2", "rad/s2", "acceleration of joint 2 at the end of the step"),
        output("qdd3", "rad/s2", "acceleration of joint 3 at the end of the step"),
        output("brake2_torque", "N.m", "torque of brake 2 on joint 2: reaction when locked, "
               "kinetic when slipping, 0 when released"),
        output("brake3_torque", "N.m", "torque of brake 3 on joint 3: reaction when locked, "
               "kinetic when slipping, 0 when released"),
        output("x_tip", "m", "tip position, x"),
        output("y_tip", "m", "tip position, y (up when inclination = pi/2)"),
        output("energy", "J", "kinetic plus potential energy, payload included"),
    )

    def _capacity(self, name):
        value = getattr(self, name)
        if value < 0.0:
            raise ValueError(f"{self.modelName}: parameter {name} = {value!r} must be >= 0 "
                             "(0: ideal brake)")
        return math.inf if value == 0.0 else value

    def create_core(self):
        arm = ArmParameters(**{p.name: getattr(self, p.name) for p in ARM_PARAMETERS})
        self.core = PassiveArmSimulator(
            arm, brake2_capacity=self._capacity("brake2_capacity"),
            brake3_capacity=self._capacity("brake3_capacity"),
            f_uncertainty=self.f_uncertainty, b_uncertainty=self.b_uncertainty,
            uncertainty_period=self.uncertainty_period,
            friction_viscous=self.friction_viscous, friction_coulomb=self.friction_coulomb,
            friction_smoothing_speed=self.friction_smoothing_speed,
            disturbance_std=self.disturbance_std, disturbance_seed=self.disturbance_seed,
            hf_disturbance_amplitude=self.hf_disturbance_amplitude,
            hf_disturbance_frequency=self.hf_disturbance_frequency,
            internal_step=self.internal_step)
        self.core.reset((self.q1_0, self.q2_0, self.q3_0),
                        (self.qd1_0, self.qd2_0, self.qd3_0))
        # Outputs exact at initialisation: the engaged brakes lock, nothing moves.
        self.core.initialize(self.start_time, self.tau1, self.brake2, self.brake3,
                             self.payload_mass)

    def step_core(self, t, dt):
        self.core.step(t, dt, self.tau1, self.brake2, self.brake3, self.payload_mass)
        self.update_outputs()

    def update_outputs(self):
        core = self.core
        self.q1, self.q2, self.q3 = core.q
        self.qd1, self.qd2, self.qd3 = core.qd
        self.qdd1, self.qdd2, self.qdd3 = core.qdd
        self.brake2_torque = core.brake2_torque
        self.brake3_torque = core.brake3_torque
        self.x_tip, self.y_tip = core.tip
        self.energy = core.energy
