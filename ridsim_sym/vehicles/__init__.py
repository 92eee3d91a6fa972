"""Vehicles: bundled vehicle files (data/*.toml), the file reader and the layout composer."""
from .registry import bundled, vehicle, vehicle_path, vehicles
from .vehicle import Vehicle

__all__ = ["Vehicle", "bundled", "vehicle", "vehicle_path", "vehicles"]
