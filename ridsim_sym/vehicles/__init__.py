"""Vehicles: bundled vehicle files (data/*.toml), the file reader and the layout composer."""
from .registry import Vehicle, bundled, vehicle, vehicles

__all__ = ["Vehicle", "bundled", "vehicle", "vehicles"]
