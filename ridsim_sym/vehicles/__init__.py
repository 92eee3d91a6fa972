"""Vehicles: bundled vehicle files (data/*.toml), the file reader and the layout composer."""
from .registry import bundled, vehicle, vehicles
from .vehicle import Vehicle

__all__ = ["Vehicle", "bundled", "vehicle", "vehicles"]
