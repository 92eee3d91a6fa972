"""HDF5 archives: one file, many runs."""
from .archive import FORMAT_VERSION, list_runs, read_run, write_report, write_run

__all__ = ["FORMAT_VERSION", "list_runs", "read_run", "write_report", "write_run"]
