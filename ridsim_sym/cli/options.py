"""What the commands share: the option groups declared once (the vehicle and its layout, the
course and speed, the executor, the absorbed-power form), the argument types, the strict JSON
printer and the progress displays."""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from ..components.terrain import COURSES, PARAMETRIC_HELP
from ..components.track import TRACK_MODELS
from ..components.wheels import MODELS as WHEEL_MODELS
from ..errors import InputError
from ..ride.absorbed_power import DEFAULT_FORM as ABSORBED_POWER, FORMS as ABSORBED_POWER_FORMS

VEHICLE_HELP = ("a bundled vehicle's name (`ridsim vehicles`) or the path of a vehicle file "
                "(`ridsim schema`)")


COURSE_HELP = (f"a built-in course ({', '.join(COURSES)}; `ridsim courses`), a parametric one "
               f"({PARAMETRIC_HELP}) or a CSV file of x, y in metres")


def vehicle_options(parser, layout=True):
    """The vehicle and its MODEL; with `layout`, also the wheel and track models, --set and
    --json (the commands that build one model)."""
    parser.add_argument("vehicle", help=VEHICLE_HELP)
    parser.add_argument("--model", default=None,
                        help="MODEL variant of the vehicle file: I, II, III, and for the M113A1 "
                             "also III-midpoint, III-shocks-125, III-shocks-all, "
                             "III-hydrogas-all, -125, -15 "
                             "(default: the file's, III)")
    if not layout:
        return
    parser.add_argument("--wheel", default=None, choices=WHEEL_MODELS,
                        help="wheel/track-terrain contact model (default: the MODEL's)")
    parser.add_argument("--track", default=None, choices=TRACK_MODELS,
                        help="track model (default: the MODEL's)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                        help="override a model parameter (SI units), repeatable")
    json_option(parser)


def course_options(parser, course, speed, seed_help=None):
    """--course (default `course`), --speed (km/h, default `speed`) and, where the course may
    be a synthetic random one, --seed."""
    parser.add_argument("--course", default=course, help=COURSE_HELP)
    if seed_help:
        parser.add_argument("--seed", type=seed_number, default=None, help=seed_help)
    parser.add_argument("--speed", type=float, default=speed, help=f"km/h (default {speed:g})")


def band_options(parser, what, samples):
    """--bands (with `what` its help), --samples (default `samples`) and --band-seed: a
    limit's interval over the estimates, forms and samples (limit_bands.py)."""
    parser.add_argument("--bands", action="store_true", help=what)
    parser.add_argument("--samples", type=int, default=samples,
                        help=f"with --bands: hypercube points per limit (default {samples})")
    parser.add_argument("--band-seed", type=seed_number, default=0,
                        help="with --bands: the hypercube's seed (default 0)")


def check_band_options(args):
    """--samples in range and SALib importable: said before any work."""
    from ..bands import salib
    if not 8 <= args.samples <= 1000:
        raise InputError(f"--samples must lie in 8 .. 1000, got {args.samples}")
    salib()


def executor_options(parser, what="run"):
    """--workers, --dask, --scheduler: where the job's cases run (make_executor)."""
    parser.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--dask", action="store_true",
                        help=f"{what} on a local Dask cluster of --workers processes")
    parser.add_argument("--scheduler", default=None, help="address of a Dask scheduler")


def make_executor(args):
    from ..solvers.executors import DaskCluster, LocalPool
    if args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    return DaskCluster(args.scheduler, args.workers) if args.scheduler or args.dask \
        else LocalPool(args.workers)


def json_option(parser):
    parser.add_argument("--json", action="store_true", help="print one JSON object")


def absorbed_power_option(parser):
    parser.add_argument("--absorbed-power", default=ABSORBED_POWER, choices=ABSORBED_POWER_FORMS,
                        help="absorbed-power form: lee-pradko, the thesis's eq 1.7 on the "
                             "spectrum (default), or filter, the NRMM-style time-domain filter "
                             "(docs/ride_metrics.md); both are always in the metrics")


def seed_number(text):
    """A seed: a whole number >= 0 (numpy's generators take no other)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a seed is a whole number >= 0, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"a seed is a whole number >= 0, got {value}")
    return value


def inches(text):
    """--rms / --heights: comma-separated inches, or 'none'."""
    if text.strip().lower() == "none":
        return ()
    try:
        return tuple(float(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a list of inches (e.g. 1,2,3)") \
            from None


def overrides(pairs):
    values = {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not sep or not name or not math.isfinite(value):
            raise InputError(f"--set expects NAME=VALUE with a finite number, got {pair!r}")
        values[name.strip()] = value
    return values


def to_json(value) -> str:
    """One JSON object, strict: a value that is not a finite number (NaN, an infinite
    speed, a limit not found) is null, as JSON has no other way to say it (json.dumps wrote
    NaN and Infinity, which no JSON reader takes)."""
    def finite(item):
        if isinstance(item, float) and not math.isfinite(item):
            return None
        if isinstance(item, dict):
            return {key: finite(v) for key, v in item.items()}
        if isinstance(item, (list, tuple)):
            return [finite(v) for v in item]
        if isinstance(item, np.generic):
            return finite(item.item())
        if isinstance(item, np.ndarray):
            return finite(item.tolist())
        return item
    return json.dumps(finite(value), allow_nan=False, default=str)


def layout_of(case):
    from ..vehicles.vehicle import layout_label
    return layout_label(case.vehicle.spec)


def progress_bar(args, **options):
    """A tqdm bar on stderr (tqdm: one well-kept library for every progress display); None
    with --json or -q, and tqdm shows nothing when stderr is not a terminal."""
    if getattr(args, "json", False) or getattr(args, "quiet", False):
        return None
    from tqdm import tqdm
    return tqdm(file=sys.stderr, disable=None, leave=False, dynamic_ncols=True, **options)


class ProgressBar:
    """Simulated time of one run (shown once the run has taken more than a few seconds)."""

    DELAY_S = 3.0

    def __init__(self, args, t_end):
        self.bar = progress_bar(args, total=round(t_end, 3), unit="s simulated",
                             delay=self.DELAY_S, bar_format="{l_bar}{bar}| t = {n:.2f} / "
                                                            "{total:.2f} s [{elapsed}]")

    def __call__(self, done, total):
        if self.bar is not None:
            self.bar.update(round(done, 3) - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


class StudyProgress:
    """Cases done (and failed) of the study's total."""

    def __init__(self, args):
        self.bar = progress_bar(args, unit="case", desc="cases")

    def __call__(self, ok, failed, remaining):
        if self.bar is not None:
            self.bar.total = ok + failed + remaining
            self.bar.set_postfix(failed=failed, refresh=False)
            self.bar.update(ok + failed - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()
