"""Figures from results."""
from .figures import ride_traces

__all__ = ["ride_traces"]
