"""Ride-quality metrics computed from results (numpy/scipy only)."""
from .metrics import lowpass, peak, rms, ride_metrics, G
from .spectra import band_rms, psd, third_octave_centres

__all__ = ["lowpass", "peak", "rms", "ride_metrics", "G", "band_rms", "psd",
           "third_octave_centres"]
