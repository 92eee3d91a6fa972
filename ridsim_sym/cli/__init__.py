"""Command line: `ridsim COMMAND ...` (DESIGN.md "CLI contract"), one module per command or
small family of commands, each with its options beside its handler:

  info           vehicles, schema, params, courses
  linear         modes, linearize, frf, spectral
  simulate       simulate
  export         export
  validate       validate (and its --bands)
  limits         limits
  nrmm           nrmm
  study          sweep, report
  sensitivities  sensitivities
  calibrate      calibrate
  optimize       optimize
  fmu            fmu
  control        control design
  bench          bench
  options        the option groups, types, JSON printer and progress displays they share
  main           the parser assembled from them, and the error and exit-code policy

main() finds a command's handler here by name (`cmd_NAME`).
"""
from .bench import cmd_bench
from .calibrate import cmd_calibrate
from .control import cmd_control
from .export import cmd_export
from .fmu import cmd_fmu
from .info import cmd_courses, cmd_params, cmd_schema, cmd_vehicles
from .limits import cmd_limits
from .linear import cmd_frf, cmd_linearize, cmd_modes, cmd_spectral
from .main import main, one_line
from .nrmm import cmd_nrmm
from .optimize import cmd_optimize
from .options import to_json as _json          # the name scripts and tests import
from .sensitivities import cmd_sensitivities
from .simulate import cmd_simulate
from .study import cmd_report, cmd_sweep
from .validate import cmd_validate

__all__ = ["main", "one_line", "_json", "cmd_bench", "cmd_calibrate", "cmd_export", "cmd_courses",
           "cmd_params", "cmd_schema", "cmd_vehicles", "cmd_limits", "cmd_frf",
           "cmd_linearize", "cmd_modes", "cmd_spectral", "cmd_nrmm", "cmd_sensitivities",
           "cmd_simulate", "cmd_report", "cmd_sweep", "cmd_validate", "cmd_control"]
