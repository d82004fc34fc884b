"""SlidingController FMU: CSMC, boundary-layer SMC or AFSC with the brake supervisor."""

import math

from pythonfmu import DefaultExperiment

from ...controller.current_loop import VoltageOutputStage
from ...controller.digital import SlidingController as SlidingControllerCore
from ...controller.sliding import LAW_NAMES, PAPER_GAMMA, PAPER_THETA0
from ..framework import CoreSlave, input, output, parameter
from ...plant.actuators.motor import MOTOR_PARAMETER_INFO, RE40_HD160
from ...plant.arm import ARM_PARAMETER_INFO, ArmParameters

DEFAULT_CENTERS = (-1.5, -0.75, 0.0, 0.75, 1.5)
DEFAULT_WIDTH = 0.375
SET_NAMES = ("VN", "N", "Z", "P", "VP")
OUTPUT_SET_NAMES = ("NL", "N", "Z", "P", "PL")
ARM = ArmParameters()
# Output modes: 0 torque (tau1_cmd drives the joint), 1 voltage (voltage_cmd drives a motor).
OUTPUT_MODES = (0, 1)
# The nominal motor constants the voltage output's current loop needs (prefixed motor_).
MOTOR_NAMES = ("resistance", "inductance", "torque_constant", "back_emf_constant",
               "gear_ratio", "gear_efficiency", "voltage_max", "current_max")



class SlidingController(CoreSlave):
    description = ("Digital sliding controller of the three-link passive arm: CSMC (eq. 3.8), "
                   "boundary-layer SMC or adaptive fuzzy sliding control (eq. 4.15), brake "
                   "logic and point-to-point supervisor; output held over each step")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.01)
    variables = (
        parameter("law", 2, None, "sliding law: 0 CSMC, 1 boundary-layer SMC, 2 AFSC",
                  integer=True),
        parameter("mode", 3, None, "3/2/1: joint 3/2/1 tracks the sinusoid (the other "
                  "passive joints braked); 0: point-to-point supervisor", integer=True),
        parameter("lambda_s", 2.0, "1/s", "sliding surface slope, S = de/dt + lambda_s e"),
        parameter("K", 1.0, "rad/s2", "switching gain of CSMC and boundary-layer SMC"),
        parameter("phi", 0.1, "rad/s", "boundary-layer thickness in S"),
        parameter("gamma", PAPER_GAMMA, "1/s2", "AFSC adaptation constant, "
                  "dtheta/dt = gamma S phi(S)"),
        parameter("k_robust", 0.0, "rad/s2", "AFSC switching gain k (paper: 0 allowed)"),
        *(parameter(f"theta0_{i}", t, "rad/s2",
                    f"initial output centre {OUTPUT_SET_NAMES[i - 1]} of the fuzzy system")
          for i, t in enumerate(PAPER_THETA0, 1)),
        *(parameter(f"mf_center_{i}", c, "rad/s",
                    f"centre of input set {SET_NAMES[i - 1]} (Gaussian) on S")
          for i, c in enumerate(DEFAULT_CENTERS, 1)),
        *(parameter(f"mf_width_{i}", DEFAULT_WIDTH, "rad/s",
                    f"standard deviation of input set {SET_NAMES[i - 1]}")
          for i in range(1, 6)),
        parameter("tau_max", 50.0, "N.m", "joint-1 torque limit"),
        *(parameter(name, getattr(ARM, name), ARM_PARAMETER_INFO[name][0],
                    f"nominal model: {ARM_PARAMETER_INFO[name][1]}")
          for name in ARM_PARAMETER_INFO),
        parameter("ref_amplitude", 0.5, "rad", "sinusoid reference amplitude"),
        parameter("ref_frequency", 1.0, "rad/s", "sinusoid reference angular frequency"),
        parameter("ref_offset", 0.0, "rad", "sinusoid reference offset"),
        parameter("target_q1", 0.0, "rad", "point-to-point target of joint 1"),
        parameter("target_q2", 0.0, "rad", "point-to-point target of joint 2"),
        parameter("target_q3", 0.0, "rad", "point-to-point target of joint 3"),
        parameter("output_mode", 0, None, "0: torque output (tau1_cmd); 1: voltage output "
                  "(voltage_cmd from a PI current loop on the input current)", integer=True),
        *(parameter(f"motor_{name}", getattr(RE40_HD160, name),
                    MOTOR_PARAMETER_INFO[name][0],
                    f"voltage output: nominal {MOTOR_PARAMETER_INFO[name][1]}")
          for name in MOTOR_NAMES),
        parameter("current_loop_bandwidth", 2 * math.pi * 100.0, "rad/s",
                  "voltage output: crossover target of the current loop"),
        input("q1", 0.0, "rad", "measured angle of joint 1"),
        input("q2", 0.0, "rad", "measured angle of joint 2 (relative)"),
        input("q3", 1.0, "rad", "measured angle of joint 3 (relative)"),
        input("qd1", 0.0, "rad/s", "measured speed of joint 1"),
        input("qd2", 0.0, "rad/s", "measured speed of joint 2"),
        input("qd3", 0.0, "rad/s", "measured speed of joint 3"),
        input("current", 0.0, "A", "measured motor current (voltage output)"),
        output("tau1_cmd", "N.m", "joint-1 torque command, held over the step"),
        output("brake2_cmd", "1", "brake 2 command (0 released, 1 engaged)"),
        output("brake3_cmd", "1", "brake 3 command (0 released, 1 engaged)"),
        output("S", "rad/s", "sliding variable of the controlled joint"),
        output("e", "rad", "tracking error q - q_ref of the controlled joint"),
        output("q_ref", "rad", "reference angle of the controlled joint"),
        output("d_hat", "rad/s2", "fuzzy disturbance estimate theta^T phi(S) (AFSC)"),
        *(output(f"theta_{i}", "rad/s2",
                 f"output centre {OUTPUT_SET_NAMES[i - 1]} (AFSC; 0 for the other laws)")
          for i in range(1, 6)),
        output("voltage_cmd", "V", "motor voltage command, held over the step (voltage "
               "output; 0 in torque output)"),
        output("singular", None, "1 while the coupling to the controlled joint is lost "
               "(torque held, adaptation frozen)", start=0, integer=True),
    )

    def _law_name(self):
        if self.law not in range(len(LAW_NAMES)):
            raise ValueError(f"{self.modelName}: parameter law = {self.law!r} is unknown "
                             "(0 CSMC, 1 boundary-layer, 2 AFSC)")
        return LAW_NAMES[self.law]

    def _output_stage(self):
        if self.output_mode not in OUTPUT_MODES:
            raise ValueError(f"{self.modelName}: parameter output_mode = "
                             f"{self.output_mode!r} is unknown (0 torque, 1 voltage)")
        if self.output_mode == 0:
            return None
        return VoltageOutputStage(*(getattr(self, f"motor_{name}") for name in MOTOR_NAMES),
                                  bandwidth=self.current_loop_bandwidth)

    def create_core(self):
        arm = ArmParameters(**{name: getattr(self, name) for name in ARM_PARAMETER_INFO})
        self.core = SlidingControllerCore.from_parameters(
            law=self._law_name(), mode=self.mode, lambda_s=self.lambda_s, K=self.K,
            phi=self.phi, gamma=self.gamma, k_robust=self.k_robust,
            theta0=[getattr(self, f"theta0_{i}") for i in range(1, 6)],
            mf_centers=[getattr(self, f"mf_center_{i}") for i in range(1, 6)],
            mf_widths=[getattr(self, f"mf_width_{i}") for i in range(1, 6)],
            tau_max=self.tau_max, arm=arm, ref_amplitude=self.ref_amplitude,
            ref_frequency=self.ref_frequency, ref_offset=self.ref_offset,
            targets=(self.target_q1, self.target_q2, self.target_q3),
            output_stage=self._output_stage())
        # Outputs exact at initialisation: the control of the first sample, no state moved.
        self.core.preview(self.start_time, self.q1, self.q2, self.q3, self.qd1, self.qd2,
                          self.qd3)

    def step_core(self, t, dt):
        self.core.step(t, dt, self.q1, self.q2, self.q3, self.qd1, self.qd2, self.qd3,
                       self.current)
        self.update_outputs()

    def update_outputs(self):
        out = self.core.output
        self.tau1_cmd = out.tau1_cmd
        self.voltage_cmd = out.voltage_cmd
        self.brake2_cmd = out.brake2_cmd
        self.brake3_cmd = out.brake3_cmd
        self.S = out.S
        self.e = out.e
        self.q_ref = out.q_ref
        self.d_hat = out.d_hat
        self.theta_1, self.theta_2, self.theta_3, self.theta_4, self.theta_5 = out.theta
        self.singular = int(out.singular)

    def core_state(self):
        return {"controller": self.core.get_state(), "start_time": self.start_time}

    def restore_core_state(self, state):
        self.core.set_state(state["controller"])
        self.start_time = state["start_time"]
