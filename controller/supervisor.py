"""Brake logic and the point-to-point supervisor of the passive manipulator (section 2).

Only joint 1 is actuated, so one link is controlled at a time and the other passive joint
is braked: controlling link 3 engages brake 2 and releases brake 3 (eq. 2.3-2.5), link 2
the reverse (eq. 2.6-2.8), link 1 engages both (eq. 2.9-2.10).

The supervisor positions all three joints in sequence. Joint 1 moves in every phase (it is
the driven joint, and the free internal dynamics while a passive link is controlled), so it
must come last; a passive joint keeps its position once its brake is engaged. The default
order is the paper's (link 3, link 2, link 1). Each phase is a quintic move of the
controlled joint from where it is when the phase starts to its target; the phase ends when
the joint has stayed inside a position and speed band around the target for a dwell time
after the move, and the next phase begins. After the last phase the supervisor keeps
holding joint 1 at its target with both brakes engaged.
"""

from __future__ import annotations

import math

from ..plant.parameters import Parameter
from .reference import QuinticReference

TARGETS = tuple(Parameter.finite(f"target_q{i}", 0.0, "rad", f"point-to-point target of joint {i}")
                for i in (1, 2, 3))
"""The declared targets ``target_q1..3`` of :class:`PointToPointSupervisor`."""

# (brake2_cmd, brake3_cmd) for each controlled joint: 1 engaged, 0 released.
BRAKES_FOR_JOINT = {3: (1.0, 0.0), 2: (0.0, 1.0), 1: (1.0, 1.0)}


def brake_commands(controlled_joint):
    """Brake commands (brake2_cmd, brake3_cmd) while ``controlled_joint`` is controlled.

    Raises
    ------
    ValueError
        If ``controlled_joint`` is not 1, 2 or 3.
    """
    try:
        return BRAKES_FOR_JOINT[controlled_joint]
    except KeyError:
        raise ValueError(f"controlled_joint = {controlled_joint!r} must be 1, 2 or 3"
                         ) from None


def _checked(name, value, positive=False):
    value = float(value)
    if not math.isfinite(value) or (positive and not value > 0.0):
        raise ValueError(f"{name} = {value!r} must be finite" + (" and > 0" if positive
                                                                else ""))
    return value


class PointToPointSupervisor:
    """Positions joints 3, 2, 1 (or ``order``) one after the other.

    Parameters
    ----------
    targets : sequence of 3 float
        Target angles (q1, q2, q3), rad.
    order : sequence of int, optional
        Joints in the order they are positioned: a permutation of (1, 2, 3) ending with 1.
    move_duration : float, optional
        Duration of each quintic move, s.
    position_tolerance : float, optional
        Settling band on |q - target|, rad.
    velocity_tolerance : float, optional
        Settling band on |q̇|, rad/s.
    dwell_time : float, optional
        Time the joint must stay inside both bands before the phase ends, s.
    """

    def __init__(self, targets, order=(3, 2, 1), move_duration=3.0,
                 position_tolerance=0.01, velocity_tolerance=0.02, dwell_time=0.2):
        targets = tuple(targets)
        if len(targets) != 3:
            raise ValueError(f"targets = {targets!r} must hold 3 angles (q1, q2, q3)")
        self.targets = tuple(_checked(f"target_q{i}", t) for i, t in enumerate(targets, 1))
        order = tuple(order)
        if sorted(order) != [1, 2, 3] or order[-1] != 1:
            raise ValueError(f"order = {order!r} must be a permutation of (1, 2, 3) "
                             "ending with joint 1")
        self.order = order
        self.move_duration = _checked("move_duration", move_duration, positive=True)
        self.position_tolerance = _checked("position_tolerance", position_tolerance, True)
        self.velocity_tolerance = _checked("velocity_tolerance", velocity_tolerance, True)
        self.dwell_time = _checked("dwell_time", dwell_time, positive=True)
        self.phase = 0
        self.move = None
        self.settled_for = 0.0
        self.done = False

    @property
    def controlled_joint(self):
        """Joint controlled in the current phase (1, 2 or 3)."""
        return self.order[self.phase]

    def _start_move(self, t, q):
        joint = self.order[self.phase]
        self.move = QuinticReference(q[joint - 1], self.targets[joint - 1], t,
                                     self.move_duration)
        self.settled_for = 0.0

    def update(self, t, dt, q, qd):
        """Advance the phase logic with the sample at ``t`` and give the reference.

        Parameters
        ----------
        t : float
            Sample time, s.
        dt : float
            Sample period, s (the dwell timer counts it).
        q, qd : sequence of 3 float
            Measured joint angles (rad) and speeds (rad/s).

        Returns
        -------
        controlled_joint : int
        q_ref, qd_ref, qdd_ref : float
            Reference of the controlled joint, rad, rad/s, rad/s².
        switched : bool
            True when this sample started a new phase (the caller resets adaptive state).
        """
        switched = False
        if self.move is None:
            self._start_move(t, q)
        else:
            i = self.order[self.phase] - 1
            inside = (t >= self.move.end_time
                      and abs(q[i] - self.targets[i]) <= self.position_tolerance
                      and abs(qd[i]) <= self.velocity_tolerance)
            self.settled_for = self.settled_for + dt if inside else 0.0
            if self.settled_for >= self.dwell_time:
                if self.phase + 1 < len(self.order):
                    self.phase += 1
                    self._start_move(t, q)
                    switched = True
                else:
                    self.done = True
        return (self.order[self.phase], *self.move.evaluate(t), switched)

    def get_state(self):
        """Phase, current move and dwell timer as a JSON-serialisable dict."""
        move = None if self.move is None else [self.move.start, self.move.target,
                                                self.move.start_time]
        return {"phase": self.phase, "move": move, "settled_for": self.settled_for,
                "done": self.done}

    def set_state(self, state):
        """Restore the state saved by :meth:`get_state`."""
        phase = int(state["phase"])
        if not 0 <= phase < len(self.order):
            raise ValueError(f"supervisor phase = {phase!r} out of range")
        self.phase = phase
        move = state["move"]
        self.move = None if move is None else QuinticReference(*move, self.move_duration)
        self.settled_for = float(state["settled_for"])
        self.done = bool(state["done"])
