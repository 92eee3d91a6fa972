"""Compose a vehicle from a checked vehicle-file spec (files.load): no equations here, only
components put together (DESIGN.md: templates are code, vehicles are data).

Zero-force configuration (sec 2.5): every spring free and the wheels just touching flat ground.
Its c.g. height is the parameter Y_cg0, which the pipeline sets so that the static c.g. height
equals the file's `hull.cg_height` (a target, see Vehicle.targets); road arms take the angle at
which their wheel touches the ground from there.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ..components import (BogieStation, Hull, HydrogasLaw, InclinedUnit, OutboardShock, PerpendicularStation,
                          RigidSeat, SuspendedSeat, Table, TrailingArmStation, UnitLaw,
                          UnsprungStation, VerticalStation, WalkingBeamStation, wheel_contact)
from ..components.track import Track, TrackData, touches_terrain
from ..components.wheels import IDLER, SPROCKET, equivalent_contact
from ..core import Model
from ..core.parameters import unknown_name_message
from ..errors import InputError
from .vehicle import Vehicle

G = 9.81
# Static-deflection estimate of a wheel on the ground, only for Newton's starting point: the
# point-contact rate of Table 4.3 (15 568 N at 0.0254 m for every model).
CONTACT_RATE_GUESS = 612_913.0


def build_vehicle(spec: dict, course, model=None, wheel=None, track=None) -> Vehicle:
    model_name = model or spec["default_model"]
    if model_name not in spec["models"]:
        raise InputError(f"{spec['name']}: " + unknown_name_message("model", model_name,
                                                                      spec["models"]))
    variant = spec["models"][model_name]
    file_wheel = variant.get("contact", spec["contact"]["model"])
    wheel = wheel or file_wheel
    track = track or variant.get("track", spec.get("track", {}).get("model", "none"))
    if track != "none" and "track" not in spec:
        raise InputError(f"{spec['name']}: has no track ([track] section) for track model {track}")
    h = spec["hull"]
    stations = variant["stations"]
    m = Model(f"{spec['name']}-{model_name}")
    sprung = h["mass"] * G / len(stations)
    for i, station in enumerate(stations, start=1):
        _check_rate(spec, model_name, i, station, sprung, h["cg_height"])
    guess_sink = np.mean([_static_deflection(s, sprung) for s in stations])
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
        if stiffness is not None and wheel != file_wheel:
            wheels = 2 if station["type"] in ("walking-beam", "bogie") else 1
            stiffness, damping = equivalent_contact(
                file_wheel, stiffness, damping, wheel, radius,
                (sprung + station.get("wheel_mass", 0.0) * G) / wheels)
        elif wheel != file_wheel:
            damping = None          # a damping alone has no model to convert it by: defaults
        for center in _station(hull, i, station, radius, y_cg0, guess, references, sprung,
                               number + 1):
            number += 1
            wheel_contact(m, f"wheel{number}", wheel, center, radius, course,
                          stiffness=stiffness, damping=damping)
            road_wheels.append((center, m.parameters[f"R_wheel{number}"].symbol))
    if track != "none":
        t = spec["track"]
        hull_wheels = []
        for name, constants in (("sprocket", SPROCKET), ("idler", IDLER)):
            a, b, radius = t[name]
            center = hull.point(a, b)
            if touches_terrain(a, [s.get("a", s.get("a_t")) for s in stations]):
                wheel_contact(m, name, wheel, center, radius, course, constants=constants,
                              face_depth=t.get("face_depth"))
            else:
                m.parameter(f"R_{name}", radius, "m", 0.01, 5.0, f"{name}: wheel radius")
            hull_wheels.append((center, m.parameters[f"R_{name}"].symbol))
        data = TrackData(**{k: t[k] for k in ("weight", "stiffness", "pretension") if k in t})
        fitted = Track(m, track, hull_wheels[0], hull_wheels[1], road_wheels, course, data)
        if track != "4":
            references.append(("L0_track", "track_loop_length", "track_setup", 0.0))
    hull.terrain_contact(course, h["front"], h["rear"], h["bottom"])
    description = {k: spec[k] for k in ("name", "description", "hull", "seat", "contact",
                                        "file") if k in spec}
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


FAR = 10.0   # a stop placed beyond any travel until the static solution places it


def unit_law(law: dict, prefix=None, references=None) -> UnitLaw:
    """UnitLaw from a file's law table. With upper_from_static the jounce clearance counts from
    the static position: the stop starts out of reach and the static solution moves it to the
    static deflection plus the clearance (a reference, see Vehicle.references)."""
    tables = {key: Table(f"{key}", law[key]["x"], law[key]["y"],
                         law[key].get("beyond", "extrapolate"), law[key].get("source", ""))
              for key in ("spring", "damper") if key in law}
    numbers = {k: v for k, v in law.items()
               if k not in ("spring", "damper", "source", "upper_from_static")}
    if law.get("upper_from_static"):
        references.append(
            (f"{prefix}_upper_limit", f"{prefix}_deflection", None, numbers["upper_limit"]))
        numbers["upper_limit"] = FAR
    return UnitLaw(**numbers, **tables)


def _check_rate(spec, model_name, i, station, load, cg_height):
    """InputError, in the file's terms, for a linear spring (no table) that would carry its
    station's share of the weight only past the c.g. height: a rate in the wrong unit, not a
    suspension (the static solution then failed on an internal parameter, Y_cg0)."""
    law = station.get("torsion" if station["type"] == "trailing-arm" else "law") or {}
    if station["type"] == "unsprung" or "spring" in law or "hydrogas" in station:
        return
    deflection = _static_deflection(station, load)
    if law.get("k", 0.0) > 0 and deflection > cg_height:
        unit = "N m/rad" if station["type"] == "trailing-arm" else "N/m"
        raise InputError(f"{spec.get('file') or spec['name']}: models.{model_name}.stations[{i}]:"
                         f" its spring (k = {law['k']:g} {unit}) would carry its share of the "
                         f"weight ({load / 1000:.3g} kN) at about {deflection:.3g} m of deflection, "
                         f"beyond the c.g. height ({cg_height:g} m): far too soft; is k in "
                         f"{unit}, not kN or N/mm?")


def _static_deflection(station, load):
    """Rough static deflection of a station's suspension under `load` (Newton's start only)."""
    kind = station["type"]
    if kind == "unsprung":
        return 0.0
    if kind == "trailing-arm":
        rate = station["torsion"].get("k", 0.0) / station["arm_length"] ** 2
    else:
        rate = station["law"].get("k", 0.0)
    return load / rate if rate > 0 else 0.05


def _station(hull, i, s, radius, y_cg0, guess, references, sprung, first_wheel):
    """Declare station i; returns its wheel centres (numbered from first_wheel)."""
    kind = s["type"]
    contact_sink = (sprung + s["wheel_mass"] * G) / CONTACT_RATE_GUESS
    if kind == "unsprung":
        return [UnsprungStation(hull, i, s["a"], s["b"], s["wheel_mass"], first_wheel
                                ).wheels[0].center]
    if kind == "vertical":
        station = VerticalStation(hull, i, s["a"], s["b"], radius, s["wheel_mass"],
                                  unit_law(s["law"], f"susp{i}", references), first_wheel)
        guess[f"y_w{i}"] = -contact_sink
        return [station.wheels[0].center]
    if kind == "perpendicular":
        station = PerpendicularStation(hull, i, s["a"], radius - y_cg0, s["wheel_mass"],
                                       unit_law(s["law"], f"susp{i}", references), first_wheel)
        guess[f"y_w{i}"] = -contact_sink
        return [station.wheels[0].center]
    if kind in ("walking-beam", "bogie"):
        return _beam_station(hull, i, s, radius, y_cg0, guess, contact_sink, first_wheel)
    # trailing arm: the zero-force angle puts the wheel on the ground (eq 5.7 solved for it)
    reach = (y_cg0 + s["b_t"] - radius) / s["arm_length"]
    arm_angle0 = ca.asin(reach)
    unit = None
    if "shock" in s:
        sh = s["shock"]
        unit = InclinedUnit(sh["a_s"], sh["b_s"], sh["S_a"], np.radians(sh["xi_deg"]),
                            unit_law(sh["law"]))
    if "hydrogas" in s:
        unit = _hydrogas_unit(s["hydrogas"], i, references)
    station = TrailingArmStation(hull, i, s["a_t"], s["b_t"], s["arm_length"], arm_angle0,
                                 s["wheel_mass"], s["arm_inertia"],
                                 unit_law(s["torsion"], f"torsion{i}", references), unit,
                                 first_wheel, s.get("cg_distance"))
    k_T = s["torsion"].get("k", 0.0)
    if k_T > 0:
        guess[f"theta_w{i}"] = -sprung * s["arm_length"] * 0.9 / k_T
    return [station.wheels[0].center]


def _hydrogas_unit(spec, i, references) -> InclinedUnit:
    """Hydrogas unit on the shock absorber's mounting points (sec 5.5), sized by the static
    solution from the torsion bar it replaces: static force (eq 5.52), static compression
    (eq 5.53) and the bar's rate seen at the unit."""
    law = dict(spec["law"])
    law.pop("source", None)
    if "damper" in law:
        d = law["damper"]
        law["damper"] = Table("damper", d["x"], d["y"], d.get("beyond", "extrapolate"),
                              d.get("source", ""))
    for parameter, output in (("static_force", "sizing_force"),
                              ("static_compression", "deflection"),
                              ("equivalent_rate", "sizing_rate")):
        references.append((f"hydrogas{i}_{parameter}", f"hydrogas{i}_{output}",
                           "hydrogas_setup", 0.0))
    return InclinedUnit(spec["a_s"], spec["b_s"], spec["S_a"], np.radians(spec["xi_deg"]),
                        HydrogasLaw(**law), kind="hydrogas")


def _beam_station(hull, i, s, radius, y_cg0, guess, contact_sink, first_wheel):
    """Walking beam or bogie: two wheels along a beam, dampers to the beam (walking beam) or to
    the wheel centres (bogie); zero-force: beam level, wheels on the ground."""
    kind = s["type"]
    numbers = (first_wheel, first_wheel + 1)
    shocks = [OutboardShock(u["a"], u["b"], l, unit_law(u["law"]))
              for u, l in zip(s.get("shocks", []), (s["l_front"], s["l_rear"]))]
    beam_law = unit_law(s["beam_law"]) if "beam_law" in s else None
    if kind == "walking-beam":
        station = WalkingBeamStation(hull, i, s["a"], radius - y_cg0, s["wheel_mass"],
                                     s["beam_inertia"], s["l_front"], s["l_rear"],
                                     unit_law(s["law"]), beam_law, shocks, numbers)
        guess[f"y_c{i}"] = -contact_sink
        return [w.center for w in station.wheels]
    half = s["wheel_mass"] / 2
    station = BogieStation(hull, i, s["a"], s["b"], s["beam_inertia"], s["l_front"],
                           s["l_rear"], radius - y_cg0 - s["b"], (half, half),
                           (unit_law(s["law"]), unit_law(s["law"])), beam_law, shocks, numbers)
    for n in numbers:
        guess[f"y_w{n}"] = -contact_sink / 2
    return [w.center for w in station.wheels]

