"""Compose a vehicle from a checked vehicle-file spec (files.load): no equations here, only
components put together (DESIGN.md: templates are code, vehicles are data).

Zero-force configuration (sec 2.5): every spring free and the wheels just touching flat ground.
Its c.g. height is the parameter Y_cg0, which the pipeline sets so that the static c.g. height
equals the file's `hull.cg_height` (a target, see Vehicle.targets); road arms take the angle at
which their wheel touches the ground from there.
"""
from __future__ import annotations

import fnmatch
import logging
from pathlib import Path

import casadi as ca
import numpy as np

from ..components import SUSPENSIONS, Hull, RigidSeat, SuspendedSeat, wheel_contact
from ..components.active import read_gain, state_feedback
from ..components.suspensions import Build
from ..components.suspensions.station import CONTACT_RATE_GUESS, G
from ..components.track import Track, TrackData, touches_terrain
from ..components.unit_law import unit_law
from ..components.wheels import IDLER, SPROCKET, equivalent_contact
from ..core import Model
from ..core.parameters import unknown_name_message
from ..errors import InputError
from .vehicle import Vehicle

LOG = logging.getLogger(__name__)


def build_vehicle(spec: dict, course, model=None, wheel=None, track=None) -> Vehicle:
    model_name = model or spec["default_model"]
    if model_name not in spec["models"]:
        raise InputError(f"{spec['name']}: " + unknown_name_message("model", model_name,
                                                                      spec["models"]))
    variant = spec["models"][model_name]
    file_wheel = variant.get("contact", spec["contact"]["model"])
    wheel = wheel or file_wheel
    damping_law = variant.get("damping_law",
                              spec["contact"].get("damping_law", "patch-deflection"))
    track = track or variant.get("track", spec.get("track", {}).get("model", "none"))
    if track != "none" and "track" not in spec:
        raise InputError(f"{spec['name']}: has no track ([track] section) for track model {track}")
    h = spec["hull"]
    stations = variant["stations"]
    m = Model(f"{spec['name']}-{model_name}")
    sprung = h["mass"] * G / len(stations)
    for i, station in enumerate(stations, start=1):
        _check_rate(spec, model_name, i, station, sprung, h["cg_height"])
    guess_sink = np.mean([SUSPENSIONS[s["type"]].static_deflection(s, sprung) for s in stations])
    wheel_load = sprung + np.mean([s["wheel_mass"] for s in stations]) * G
    contact_sink = wheel_load / CONTACT_RATE_GUESS
    y_cg0 = m.parameter("Y_cg0", h["cg_height"] + guess_sink + contact_sink, "m", 0.01, 20.0,
                        "c.g. height in the zero-force configuration (set by the static "
                        "solution: the static c.g. height is the file's cg_height)")
    hull = Hull(m, h["mass"], h["pitch_inertia"], y_cg0=y_cg0, x_cg0=-h["front"])
    m.output("hull_cg_height", hull.frame.origin[1], "m", "hull c.g. height above the datum")
    guess = {"y_h": -(guess_sink + contact_sink)}
    references = []
    seat = spec["seat"]
    if seat["type"] == "rigid":
        RigidSeat(hull, seat["a"], seat["b"])
    elif seat["type"] == "suspended":
        SuspendedSeat(hull, seat["a"], seat["b"], seat["free_length"], seat["mass"],
                      unit_law(seat["law"]))
        rate = seat["law"].get("k", 0.0)
        guess["y_0"] = -seat["mass"] * G / rate if rate > 0 else 0.0
    road_wheels = []
    number = 0
    for i, station in enumerate(stations, start=1):
        radius = station.get("radius", spec["contact"]["radius"])
        # a station's contact constants are in the file's wheel model's units (wheels.UNITS);
        # another model (--wheel) takes their equivalent: the same static deflection and
        # vertical damping under the station's static wheel load
        stiffness, damping = station.get("contact_stiffness"), station.get("contact_damping")
        kind = SUSPENSIONS[station["type"]]
        if stiffness is not None and wheel != file_wheel:
            wheels = len(kind.wheel_xs(station))
            stiffness, damping = equivalent_contact(
                file_wheel, stiffness, damping, wheel, radius,
                (sprung + station.get("wheel_mass", 0.0) * G) / wheels)
        elif wheel != file_wheel:
            damping = None          # a damping alone has no model to convert it by: defaults
        build = Build(i, radius, y_cg0, sprung, number + 1, guess, references)
        for w in kind.from_spec(hull, station, build).wheels:
            number += 1
            wheel_contact(m, f"wheel{number}", wheel, w.center, radius, course,
                          stiffness=stiffness, damping=damping, damping_law=damping_law)
            road_wheels.append((w.center, m.parameters[f"R_wheel{number}"].symbol))
    if track != "none":
        t = spec["track"]
        hull_wheels = []
        for name, constants in (("sprocket", SPROCKET), ("idler", IDLER)):
            a, b, radius = t[name]
            center = hull.point(a, b)
            if touches_terrain(a, [SUSPENSIONS[s["type"]].station_x(s) for s in stations]):
                wheel_contact(m, name, wheel, center, radius, course, constants=constants,
                              face_depth=t.get("face_depth"), damping_law=damping_law)
            else:
                m.parameter(f"R_{name}", radius, "m", 0.01, 5.0, f"{name}: wheel radius")
            hull_wheels.append((center, m.parameters[f"R_{name}"].symbol))
        data = TrackData(**{k: t[k] for k in ("weight", "stiffness", "pretension",
                                              "rests_on_wheels") if k in t},
                         strand_supports=tuple(t.get("strand_supports", ())))
        if data.strand_supports and data.strand_supports[-1] > len(road_wheels):
            raise InputError(f"{spec['name']}: [track] strand_supports: road wheel "
                             f"{data.strand_supports[-1]}, but MODEL {model_name} has "
                             f"{len(road_wheels)}")
        fitted = Track(m, track, hull_wheels[0], hull_wheels[1], road_wheels, course, data)
        if track != "4":
            references.append(("L0_track", "track_loop_length", "track_setup", 0.0))
    hull.terrain_contact(course, h["front"], h["rear"], h["bottom"])
    if "control" in variant:                   # the gain file beside the vehicle file
        folder = Path(spec["file"]).parent if "file" in spec else Path.cwd()
        state_feedback(m, read_gain(folder / variant["control"]["gain"]), references,
                       f"{spec['name']} MODEL {model_name}: control", course,
                       variant["control"].get("sensors"))
    _calibrated(m, spec, model_name)
    description = {k: spec[k] for k in ("name", "description", "hull", "seat", "contact",
                                        "file", "calibration") if k in spec}
    description.update({"model": model_name, "wheel": wheel, "track": track,
                        "stations": stations, "track_spec": fitted.spec() if track != "none"
                        else None})
    vehicle = Vehicle(spec["name"], m, description, spec.get("estimates", []), guess, references)
    corners = [hull.point(a, b) for a, b in ((h["front"], h["top"]), (h["front"], h["bottom"]),
                                              (h["rear"], h["bottom"]), (h["rear"], h["top"]))]
    wheels = road_wheels + (hull_wheels if track != "none" else [])
    vehicle.outline = ca.Function(
        "outline", [m.time, m.q, m.parameters.symbols],
        [ca.horzcat(*corners), ca.horzcat(*[c for c, _ in wheels]),
         ca.vertcat(*[r for _, r in wheels])], ["t", "q", "p"], ["hull", "centers", "radii"])
    vehicle.tracked = track != "none"
    vehicle.targets = [("Y_cg0", "hull_cg_height", h["cg_height"])]
    return vehicle


def _calibrated(m: Model, spec: dict, model_name: str):
    """A calibration's scales (`ridsim calibrate`'s overlay) on the parameters' values: each
    pattern on every parameter of this MODEL it matches. A MODEL the runs were not simulated
    with is said in the log: the scales of its estimates were fitted through another model.
    Then a design's scales and values (`ridsim optimize`'s overlay), pattern by pattern."""
    calibration = spec.get("calibration")
    if calibration is not None:
        _scaled(m, spec, model_name, calibration)
    design = spec.get("design")
    if design is not None:
        _designed(m, spec, model_name, design)


def _designed(m: Model, spec: dict, model_name: str, design: dict):
    """A design's scales and values. It was made for the file's default MODEL: a pattern that
    matches nothing there is an error; built as another MODEL, it is said in the log."""
    names = m.parameters.names
    where = spec.get("file") or spec["name"]
    for table, apply in (("scales", m.parameters.scale_default),
                         ("values", m.parameters.set_default)):
        for pattern, number in design.get(table, {}).items():
            matched = fnmatch.filter(names, pattern)
            if not matched and model_name == spec["default_model"]:
                raise InputError(f"{where}: design.{table}: "
                                 + unknown_name_message("parameter", pattern, names))
            if not matched:
                LOG.warning("%s: designed as MODEL %s, built as MODEL %s: design.%s's %s "
                            "matches no parameter here", where, spec["default_model"],
                            model_name, table, pattern)
            for name in matched:
                apply(name, number)


def _scaled(m: Model, spec: dict, model_name: str, calibration: dict):
    names = m.parameters.names
    models = calibration.get("models") or []
    for pattern, factor in calibration["scales"].items():
        matched = fnmatch.filter(names, pattern)
        if not matched and model_name in models:
            raise InputError(f"{spec.get('file') or spec['name']}: calibration.scales: "
                             + unknown_name_message("parameter", pattern, names))
        for name in matched:
            m.parameters.scale_default(name, factor)
    if models and model_name not in models:
        LOG.warning("%s: calibrated with MODEL %s, built as MODEL %s: its scales were fitted "
                    "through the other model", spec["name"], "/".join(models), model_name)


def _check_rate(spec, model_name, i, station, load, cg_height):
    """InputError, in the file's terms, for a linear spring (no table) that would carry its
    station's share of the weight only past the c.g. height: a rate in the wrong unit, not a
    suspension (the static solution then failed on an internal parameter, Y_cg0)."""
    kind = SUSPENSIONS[station["type"]]
    spring = kind.linear_spring(station)
    if spring is None:
        return
    rate, unit = spring
    deflection = kind.static_deflection(station, load)
    if rate > 0 and deflection > cg_height:
        raise InputError(f"{spec.get('file') or spec['name']}: models.{model_name}.stations[{i}]:"
                         f" its spring (k = {rate:g} {unit}) would carry its share of the "
                         f"weight ({load / 1000:.3g} kN) at about {deflection:.3g} m of deflection, "
                         f"beyond the c.g. height ({cg_height:g} m): far too soft; is k in "
                         f"{unit}, not kN or N/mm?")
