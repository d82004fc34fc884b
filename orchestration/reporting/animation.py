"""An animation of the arm (GIF): links, joints, brakes engaged or released, payload.

Frames are taken from a run's recorded joint angles, decimated to :data:`FPS` frames per
simulated second (real time), drawn with matplotlib's object API and written by
``PillowWriter``. Joint 1 (actuated) is a black square; the brakes at joints 2 and 3 are
filled circles when engaged and hollow when released (from the controller's brake
commands); the tip marker's area grows with the tip mass (end-effector plus payload, from
the scenario's start values and events). Each frame names the joint controlled then, which
the point-to-point supervisor changes (:func:`~passive_arm.reporting.metrics.controlled_segments`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from passive_arm.plant.arm import ArmParameters, joint_positions
from passive_arm.reporting.metrics import controlled_segments

FPS = 15
FIGSIZE_IN = (4.6, 4.6)
DPI = 80
ARM = ArmParameters()
BRAKE_SIGNALS = {2: "controller.brake2_cmd", 3: "controller.brake3_cmd"}
SLIP_SPEED = 1e-6
"""Joint speed (rad/s) above which an engaged brake is drawn as slipping."""


def _get(result, name, default=None):
    if isinstance(result, dict):
        return result.get(name, default)
    return getattr(result, name, default)


def joint_points(q1, q2, q3, l1, l2, l3):
    """Plane positions of joint 1 (origin), joint 2, joint 3 and the tip
    (:func:`passive_arm.plant.arm.joint_positions` at each sample).

    Returns
    -------
    ndarray
        Shape (n, 4, 2) for n samples of the angles (rad); lengths in m.
    """
    q1, q2, q3 = (np.atleast_1d(np.asarray(q, float)) for q in (q1, q2, q3))
    points = np.zeros((q1.size, 4, 2))
    points[:, 1:, :] = np.array([joint_positions(a, b, c, l1, l2, l3)
                                 for a, b, c in zip(q1, q2, q3)]).reshape(-1, 3, 2)
    return points


def tip_mass(scenario: dict, time) -> np.ndarray:
    """Tip mass m3 + payload_mass (kg) at each time, from start values and events."""
    plant = scenario.get("components", {}).get("plant", {})
    m3 = float(plant.get("parameters", {}).get("m3", ARM.m3))
    payload = np.full(np.shape(time), float(plant.get("start", {}).get("payload_mass", 0.0)))
    for event in sorted(scenario.get("events", []), key=lambda e: e["time"]):
        if "plant.payload_mass" in event["set"]:
            payload[np.asarray(time) >= event["time"]] = float(event["set"]["plant.payload_mass"])
    return m3 + payload


def joint_at(times, segments) -> list:
    """The joint controlled at each of ``times``, from ``(start, end, joint)`` stretches
    that tile the run (a time on a switch belongs to the stretch it starts)."""
    starts = np.array([start for start, _end, _joint in segments])
    index = np.clip(np.searchsorted(starts, np.asarray(times, float), side="right") - 1,
                    0, len(segments) - 1)
    return [segments[i][2] for i in index]


def frame_indices(time, fps=FPS) -> np.ndarray:
    """Sample indices nearest to a uniform grid of ``fps`` frames per simulated second."""
    time = np.asarray(time, float)
    if time.size == 0:
        return np.zeros(0, dtype=int)
    grid = np.arange(time[0], time[-1] + 0.5 / fps, 1.0 / fps)
    return np.unique(np.clip(np.searchsorted(time, grid), 0, time.size - 1))


class BlittingPillowWriter(PillowWriter):
    """PillowWriter fed by blitting: the static axes are drawn once, each frame only
    redraws the moving artists (a full redraw per frame costs ~0.1 s)."""

    def grab_blitted(self, canvas, background, artists):
        canvas.restore_region(background)
        for artist in artists:
            artist.axes.draw_artist(artist)
        frame = np.asarray(canvas.buffer_rgba()).copy()
        self._frames.append(Image.fromarray(frame, "RGBA"))


def write_animation(result, path, label: str = "", fps: int = FPS) -> Path:
    """Write a GIF of the run's arm motion to ``path`` (whole, then renamed).

    Parameters
    ----------
    result : RunResult or mapping
        Needs ``plant.q1..q3``; uses the brake commands when recorded.
    path : path
    label : str
        Title prefix.
    fps : int
        Frames per simulated second (the GIF plays in real time).

    Returns
    -------
    Path
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    time = np.asarray(_get(result, "time"), float)
    sig = _get(result, "signals")
    missing = [f"plant.q{i}" for i in (1, 2, 3) if f"plant.q{i}" not in sig]
    if missing:
        raise ValueError(f"cannot animate: signals {missing} not recorded")
    scenario = _get(result, "scenario") or {}
    params = {**vars(ARM), **scenario.get("components", {}).get("plant", {})
              .get("parameters", {})}
    idx = frame_indices(time, fps)
    points = joint_points(sig["plant.q1"][idx], sig["plant.q2"][idx], sig["plant.q3"][idx],
                          params["l1"], params["l2"], params["l3"])
    brakes = {j: (np.asarray(sig[name], float)[idx] > 0.5 if name in sig else None)
              for j, name in BRAKE_SIGNALS.items()}
    moving = {j: (np.abs(np.asarray(sig[f"plant.qd{j}"], float)[idx]) > SLIP_SPEED
                  if f"plant.qd{j}" in sig else np.zeros(idx.size, bool)) for j in (2, 3)}
    mass = tip_mass(scenario, time[idx])
    joints = joint_at(time[idx], controlled_segments(time, sig, scenario))

    # A fixed layout: a layout engine would re-run on every frame.
    fig = Figure(figsize=FIGSIZE_IN, dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.14, 0.11, 0.82, 0.8))
    reach = params["l1"] + params["l2"] + params["l3"]
    ax.set_xlim(-1.05 * reach, 1.05 * reach)
    ax.set_ylim(-1.05 * reach, 1.05 * reach)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    links, = ax.plot([], [], "-", color="tab:blue", linewidth=3)
    ax.plot([0.0], [0.0], "s", color="black", markersize=9)  # joint 1, the actuator
    brake_markers = {j: ax.plot([], [], "o", markersize=10, markeredgewidth=2,
                                color="tab:red")[0] for j in (2, 3)}
    tip = ax.scatter([0.0], [0.0], s=[1.0], color="tab:green", zorder=3)
    trail, = ax.plot([], [], "-", color="tab:green", linewidth=0.6, alpha=0.5)
    text = ax.text(0.02, 0.98, "", transform=ax.transAxes, va="top", fontsize=8,
                   family="monospace")
    ax.set_title(label, fontsize=9)
    artists = [links, *brake_markers.values(), tip, trail, text]
    for artist in artists:
        artist.set_animated(True)
    fig.canvas.draw()
    background = fig.canvas.copy_from_bbox(fig.bbox)
    # Pillow picks the format from the extension, so the partial name keeps ".gif".
    partial = path.with_name(f".{path.stem}.partial{path.suffix}")
    writer = BlittingPillowWriter(fps=fps)
    with writer.saving(fig, str(partial), dpi=DPI):
        for k in range(len(idx)):
            p = points[k]
            links.set_data(p[:, 0], p[:, 1])
            states = []
            for j, marker in brake_markers.items():
                marker.set_data([p[j - 1, 0]], [p[j - 1, 1]])
                engaged = brakes[j] is None or bool(brakes[j][k])
                slipping = engaged and bool(moving[j][k])
                marker.set_markerfacecolor("tab:orange" if slipping else
                                           "tab:red" if engaged else "white")
                states.append(f"brake{j} " + ("SLIP" if slipping else
                                              "ON  " if engaged else "off "))
            tip.set_offsets([p[3]])
            tip.set_sizes([60.0 * mass[k]])
            start = max(0, k - 3 * fps)
            trail.set_data(points[start:k + 1, 3, 0], points[start:k + 1, 3, 1])
            controlled = f"joint {joints[k]}" if joints[k] else "joint not recorded"
            text.set_text(f"t = {time[idx[k]]:5.2f} s  tip {mass[k]:.2f} kg\n"
                          + "  ".join(states) + f"\n{controlled} controlled")
            writer.grab_blitted(fig.canvas, background, artists)
    partial.replace(path)
    return path
