"""Bundled vehicles by name (the TOML files in vehicles/data), or any vehicle file by path."""
from __future__ import annotations

from pathlib import Path

from ..core.parameters import unknown_name_message
from ..errors import InputError
from .files import BUNDLED, load
from .layout import build_vehicle
from .vehicle import Vehicle

DATA = BUNDLED


def bundled() -> dict[str, Path]:
    return {path.stem: path for path in sorted(DATA.glob("*.toml"))}


def vehicle_path(name: str) -> Path:
    """The file of a bundled vehicle by name, or `name` as a path to a vehicle file."""
    files = bundled()
    if name in files:
        return files[name]
    if name.endswith(".toml") or Path(name).exists():
        return Path(name)
    raise InputError(unknown_name_message("vehicle", name, files))


def vehicle(name: str, course, model: str | None = None, wheel: str | None = None,
            track: str | None = None) -> Vehicle:
    """A bundled vehicle by name, or a vehicle file by path, built for `course`."""
    return build_vehicle(load(vehicle_path(name)), course, model=model, wheel=wheel, track=track)


def vehicles() -> dict[str, str]:
    """Bundled vehicle names and their one-line descriptions."""
    return {name: load(path)["description"] for name, path in bundled().items()}


def extends_reference(vehicle_file, overlay) -> str:
    """What an overlay file at `overlay` writes in `extends` for `vehicle_file`: a bundled
    vehicle by name, any other file by its path from the overlay's folder."""
    import os
    source = Path(vehicle_file).resolve()
    named = {p.resolve(): name for name, p in bundled().items()}
    return named.get(source) or os.path.relpath(source, Path(overlay).resolve().parent)


def toml_value(value) -> str:
    """A TOML value of a str, number or list of them (JSON's string escapes are TOML's): what
    the overlays a command writes are made of."""
    import json
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    return repr(float(value))
