"""Ride-quality metrics computed from results (numpy/scipy only)."""
from .metrics import lowpass, peak, rms, ride_metrics, G

__all__ = ["lowpass", "peak", "rms", "ride_metrics", "G"]
