"""HDF5 archives: one file, many runs."""
from .archive import (FORMAT_VERSION, list_runs, open_run, read_parameter_table, read_result,
                      read_run, read_study, write_report, write_run, write_study_rows)
from .result import RunResult

__all__ = ["FORMAT_VERSION", "list_runs", "open_run", "read_parameter_table", "read_result",
           "read_run", "RunResult", "read_study", "write_report", "write_run", "write_study_rows"]
