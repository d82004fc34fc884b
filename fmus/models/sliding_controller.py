"""SlidingController FMU: CSMC, boundary-layer SMC or AFSC with the brake supervisor."""

from pythonfmu import DefaultExperiment

from ..framework import CoreSlave, input, output, parameter_variables
from ...controller.digital import PARAMETERS
from ...controller.digital import SlidingController as SlidingControllerCore
from ...controller.fuzzy import SET_LABELS


class SlidingController(CoreSlave):
    description = ("Digital sliding controller of the three-link passive arm: CSMC (eq. 3.8), "
                   "boundary-layer SMC or adaptive fuzzy sliding control (eq. 4.15), brake "
                   "logic and point-to-point supervisor; output held over each step")
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=0.01)
    variables = (
        *parameter_variables(PARAMETERS),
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
                 f"output centre {label} (AFSC; 0 for the other laws)")
          for i, label in enumerate(SET_LABELS, 1)),
        output("voltage_cmd", "V", "motor voltage command, held over the step (voltage "
               "output; 0 in torque output)"),
        output("singular", None, "1 while the coupling to the controlled joint is lost "
               "(torque held, adaptation frozen)", start=0, integer=True),
    )

    def create_core(self):
        self.core = SlidingControllerCore.from_parameters(
            **{p.name: getattr(self, p.name) for p in PARAMETERS})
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
