"""Figures from results: traces, spectra, speed sweeps, frequency responses, mode shapes on the
vehicle outline, animation."""
from .figures import (band_chart, band_spectrum, component_traces, course_spectra, estimated_psd,
                      force_path_chart, frequency_response, nrmm_curves, ride_traces, spectra,
                      speed_sweep)
from .study import study_figures
from .vehicle import animate, mode_shapes

__all__ = ["animate", "band_chart", "band_spectrum", "component_traces", "course_spectra", "estimated_psd",
           "force_path_chart",
           "frequency_response", "mode_shapes", "nrmm_curves", "ride_traces", "spectra",
           "speed_sweep", "study_figures"]
