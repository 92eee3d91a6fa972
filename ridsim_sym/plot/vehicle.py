"""The vehicle drawn: mode shapes on its outline, and an animation of a run (GIF).

Both take the vehicle's `outline` Function (t, q, p) -> hull corners, wheel centres, radii, so
they work for any layout. The track is drawn as the taut belt around its wheels (the terrain
deflection of the spans is in the model, not in the drawing).
"""
from __future__ import annotations

import casadi as ca
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.patches import Circle, Polygon

from ..io.files import written
from .figures import _panels, _save


def _shape(outline, t, q, p):
    hull, centers, radii = (np.array(v) for v in outline(t, q, p))
    return hull, centers, radii.ravel()


def _belt(centers, radii, road_wheels):
    """Spans of the taut belt around idler, road wheels (rear to front) and sprocket: a list of
    (2, 2) arrays (the wraps are the wheels' own arcs)."""
    from ..components.track import belt_path
    order = [road_wheels + 1, *range(road_wheels - 1, -1, -1), road_wheels]
    circles = [ca.DM(centers[:, i]) for i in order]
    spans, _, _ = belt_path(circles, [float(radii[i]) for i in order])
    return [np.array([np.array(T1).ravel(), np.array(T2).ravel()]) for T1, T2, _n in spans]


def _draw(ax, hull, centers, radii, tracked, road_wheels, style, lifted=()):
    """The outline; a wheel whose index is in `lifted` (off the ground) drawn red and filled."""
    artists = [ax.add_patch(Polygon(hull.T, closed=True, fill=False, **style))]
    for k, ((x, y), r) in enumerate(zip(centers.T, radii)):
        off = {**style, "color": "C3", "fill": True, "alpha": 0.5} if k in lifted else style
        artists.append(ax.add_patch(Circle((x, y), r, **{"fill": False, **off})))
    if tracked:
        for span in _belt(centers, radii, road_wheels):
            artists += ax.plot(span[:, 0], span[:, 1], **style)
    return artists


def mode_shapes(vehicle, p, q_static, modes, path=None, count=None, amplitude=0.15,
                fig=None):
    """One panel per mode: the static outline (grey) and the mode shape scaled so its largest
    displacement of a drawn point is `amplitude` m (said in the title: an exaggeration), on
    axes in metres, the front marked; each panel gives the frequency and the mode's damping
    ratio (Modes.modal_damping_ratio)."""
    outline = vehicle.outline
    rest = _shape(outline, 0.0, q_static, p)
    road = rest[1].shape[1] - (2 if vehicle.tracked else 0)
    count = count or len(modes.f_hz)
    fig, axes, own = _panels(fig, None, count, 1, (8, 1.9 * count), squeeze=False)
    # the modes' coordinates (the mechanical ones: not a valve's or an actuator's state)
    rows = [vehicle.model.coordinate_names.index(name) for name in modes.coordinate_names]
    for k, ax in enumerate(axes[:, 0]):
        shape = np.zeros(len(q_static))
        shape[rows] = np.asarray(modes.shapes)[:, k]
        probe = _shape(outline, 0.0, q_static + 1e-3 * shape / np.max(np.abs(shape)), p)
        moved = max(np.max(np.abs(probe[0] - rest[0])), np.max(np.abs(probe[1] - rest[1])))
        scale = amplitude * 1e-3 / max(moved, 1e-12)
        bent = _shape(outline, 0.0, q_static + scale * shape / np.max(np.abs(shape)), p)
        _draw(ax, *rest, vehicle.tracked, road, {"color": "0.7", "lw": 0.8})
        _draw(ax, *bent, vehicle.tracked, road, {"color": "C3", "lw": 1.2})
        ax.axhline(0, color="0.4", lw=0.8)
        ax.set_aspect("equal")
        ax.set_ylabel("y (m)", fontsize=8)
        ax.tick_params(labelsize=7)
        front = rest[0][:, np.argmax(rest[0][0])]                  # the hull's front corner
        ax.annotate("front", xy=front, xytext=(8, 0), textcoords="offset points",
                    fontsize=7, va="center", arrowprops={"arrowstyle": "<-", "lw": 0.8})
        zeta = (np.nan if modes.modal_damping_ratio is None
                else modes.modal_damping_ratio[k])
        ax.set_title(f"mode {k + 1}: {modes.f_hz[k]:.3f} Hz, damping ratio {zeta:.3f}, "
                     f"dominant {modes.dominant[k]}", fontsize=9, loc="left")
        ax.autoscale_view()
    axes[-1, 0].xaxis.label.set_fontsize(8)
    return _save(fig, axes[-1, 0], path, f"{modes.stiffness} stiffness; shapes drawn "
                 f"exaggerated, the largest displacement {amplitude:g} m (grey: at rest)",
                 "x along the course (m), the vehicle facing right", own)


def animate(vehicle, result, course, p, path, fps=15, window=4.0):
    """GIF of the run: hull, wheels, belt and terrain, following the vehicle."""
    outline = vehicle.outline
    p = np.asarray(p)
    step = max(1, int(round(1.0 / (fps * (result.t[1] - result.t[0])))))
    frames = range(0, len(result.t), step)
    first = _shape(outline, result.t[0], result.q[0], p)
    road = first[1].shape[1] - (2 if vehicle.tracked else 0)
    fig, ax = plt.subplots(figsize=(8, 3.2))
    x_ground = np.linspace(-20, 400, 20000)
    ax.plot(x_ground, np.array(course.height(ca.DM(x_ground[None, :]))).ravel(), color="0.3")
    ax.set_aspect("equal")
    ax.set_xlabel("distance along the course x (m)")
    ax.set_ylabel("height y (m)")
    drawn = []
    # each drawn wheel's contact flag (outline order: road wheels, then sprocket and idler)
    names = [f"wheel{k + 1}" for k in range(road)] + (["sprocket", "idler"] if vehicle.tracked
                                                        else [])
    contact = [result.outputs.get(f"{name}_contact") for name in names]

    def frame(i):
        for artist in drawn:
            artist.remove()
        drawn.clear()
        shape = _shape(outline, result.t[i], result.q[i], p)
        lifted = {k for k, flags in enumerate(contact)
                  if flags is not None and flags[i] < 0.5 and k < road}
        drawn.extend(_draw(ax, *shape, vehicle.tracked, road, {"color": "C0", "lw": 1.2},
                           lifted))
        centre = 0.5 * (shape[0][0].max() + shape[0][0].min())
        ax.set_xlim(centre - window, centre + window)
        ax.set_ylim(-0.5, shape[0][1].max() + 0.8)
        off = ", ".join(names[k] for k in sorted(lifted))
        ax.set_title(f"t = {result.t[i]:.2f} s" + (f"; off the ground (red): {off}" if off
                                                    else ""), fontsize=9)
        return drawn

    animation = FuncAnimation(fig, frame, frames=frames, blit=False)
    with written(path) as scratch:               # whole or not at all
        animation.save(scratch, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path
