"""Vehicles composed from components, and the registry of bundled vehicles."""
from .registry import VEHICLES, Vehicle, vehicle

__all__ = ["VEHICLES", "Vehicle", "vehicle"]
