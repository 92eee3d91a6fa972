"""NRMM ride and shock curves of the M113A1, laden (config A) and unladen (config B), as
docs/nrmm_m113a1.md gives them. Runs `ridsim nrmm` for each (as a user would, each timed from
the command line), then writes the document and copies the figures beside it:

    .venv/bin/python scripts/nrmm_m113a1.py [--seeds 3] [--workers 2] [--compare-scan]
        [--write docs/nrmm_m113a1.md]

The archives and CSVs stay under results/ (not committed); a second run resumes from them.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {"A": "laden", "B": "unladen"}

READING = """How to read them:

- **Roughness.** The ride curve's courses are `random:RMS:SEED` (ridsim_sym/components/terrain.py):
  the spectral model calibrated on LETE48 (ISO 8608 shape, waviness 2, roll-off below 7.38 m;
  docs/calibration_courses.md), 500 m long, with the rms elevation of Table 3.1's definition
  (about the mean). NRMM's rms detrends (the elevations after removing the trend; wavelengths
  over about 3 m): on these courses it is 0.45 of Table 3.1's, the "NRMM rms" column, which is
  the one to hand to NRMM. The calibrated LETE48 (2.32 in by Table 3.1, 70 m) is 1.06 in in
  NRMM's sense.
- **Stationary window.** Absorbed power (the vertical seat acceleration weighted by the
  thesis's eq 1.7, ride/absorbed_power.py; docs/ride_metrics.md) is averaged from the moment
  the vehicle's rear is on the course plus 2 s (the bounce and pitch modes' time constants are below 0.5 s) for 25 s, the
  time for a ~10 % statistical error on a response of ~4 Hz bandwidth (speeds.py). The courses
  are long enough for that window at 64 km/h, the M113A1's top speed.
- **Seeds.** Each roughness is searched on every course sample; the table gives the mean, the
  standard deviation and the range. Where a sample is not limited inside 3-64 km/h the row says
  so and the mean is of the others.
- **Shock.** The 2.5 g peak (25 Hz low-pass) at the driver's seat over half-rounds of each
  height. The hull's bottom corners have a stiff terrain contact (components/hull.py); it
  does not engage at these limits (over 10, 12 and 16 in at the limiting speeds of A and B the
  corner forces stay 0 N), so the curves stand as run.
- **What is not validated.** The thesis reports no NRMM curve for the M113A1. Its statements
  about LETE48 (17.5 km/h unladen, 14 laden) and the pave are the only checks
  (docs/calibration_courses.md): the course is fitted to both, and meets them at -13 % (B) and
  +12 % (A), for our laden vehicle rides better than the unladen one, the reverse of the
  field; both curves inherit that ordering.
"""


def run(config, seeds, workers, scan=False):
    out = ROOT / "results" / f"nrmm_m113a1-{config}{'-scan' if scan else ''}.h5"
    command = [sys.executable, "-m", "ridsim_sym", "nrmm", f"m113a1-{config}",
               "--seeds", str(seeds), "--workers", str(workers), "--out", str(out), "--json",
               *(["--scan"] if scan else [])]
    start = time.perf_counter()
    done = subprocess.run(command, cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    wall = time.perf_counter() - start
    if done.returncode:
        sys.exit(f"{' '.join(command)} failed: {done.stderr.strip()}")
    report = json.loads(done.stdout)
    return report, wall, " ".join(["ridsim", *command[3:]]).replace(str(ROOT) + "/", "")


def table(config, report, wall, command) -> list[str]:
    number = lambda value, form: "-" if value is None else format(value, form)
    lines = [f"## m113a1-{config} ({CONFIGS[config]}), MODEL III", "",
             f"`{command}`: {wall / 60:.1f} min on two cores ({report['runs']} runs, "
             f"{report['kept']} of {report['searches']} limits from an earlier run).", "",
             "Ride-limiting speed (6 W absorbed power at the driver's seat):", "",
             "| rms in (Table 3.1) | rms in (NRMM) | mean km/h | sd km/h | range km/h | per seed "
             "km/h | note |", "|---|---|---|---|---|---|---|"]
    for r in report["ride"]:
        spread = f"{r['min_kmh']:.1f}-{r['max_kmh']:.1f}" if r["found"] else "-"
        seeds = ", ".join(number(v, ".1f") for v in r["by_seed"])
        lines.append(f"| {r['rms_in']:g} | {r['rms_nrmm_in']:.2f} | "
                     f"{number(r['speed_kmh'], '.1f')} | {number(r['std_kmh'], '.1f')} | "
                     f"{spread} | {seeds} | {r['note']} |")
    lines += ["", "Shock-limiting speed (2.5 g peak at the driver's seat):", "",
              "| half-round in | km/h | note |", "|---|---|---|"]
    for r in report["shock"]:
        lines.append(f"| {r['height_in']:g} | {number(r['speed_kmh'], '.1f')} | {r['note']} |")
    figure = ROOT / "docs" / f"nrmm_m113a1-{config}.png"
    shutil.copyfile(report["figure"], figure)
    lines += ["", f"![NRMM curves, m113a1-{config}]({figure.name})", ""]
    return lines


def compared(config, hinted, scanned) -> list[str]:
    """Every limit of the two jobs side by side: the ride searches begun at the spectral
    estimate against the scan from 3 km/h (the commit before them searched so)."""
    (a, wall_a, _), (b, wall_b, command) = hinted, scanned
    tol = a["tol_kmh"]
    lines = [f"### m113a1-{config}: the spectral starts against the scan", "",
             f"`{command}` (every ride search from 3 km/h): {wall_b / 60:.1f} min, "
             f"{b['runs']} runs; begun at the spectral estimate: {wall_a / 60:.1f} min, "
             f"{a['runs']} runs (x{wall_b / wall_a:.2f} in time, x{b['runs'] / a['runs']:.2f} "
             "in runs).", "",
             "| limit | sample | spectral start km/h | limit km/h | scan's km/h | difference |",
             "|---|---|---|---|---|---|"]
    worst = 0.0
    for ra, rb in zip(a["ride"], b["ride"]):
        for seed, (va, vb) in enumerate(zip(ra["by_seed"], rb["by_seed"])):
            start = ra.get("starts_kmh", [None] * len(ra["by_seed"]))[seed]
            diff = "-" if va is None or vb is None else f"{va - vb:+.2f} km/h"
            if va is not None and vb is not None:
                worst = max(worst, abs(va - vb) / max(tol, 0.01 * vb))
            elif (va is None) != (vb is None):
                worst = float("inf")
            number = lambda v: "-" if v is None else f"{v:.2f}"
            lines.append(f"| ride {ra['rms_in']:g} in | {seed} | {number(start)} | "
                         f"{number(va)} | {number(vb)} | {diff} |")
    for ra, rb in zip(a["shock"], b["shock"]):
        same = ra["speed_kmh"] == rb["speed_kmh"]
        lines.append(f"| shock {ra['height_in']:g} in | - | (scanned) | "
                     f"{'-' if ra['speed_kmh'] is None else format(ra['speed_kmh'], '.2f')} | "
                     f"{'-' if rb['speed_kmh'] is None else format(rb['speed_kmh'], '.2f')} | "
                     f"{'same' if same else 'differs'} |")
    lines += ["", f"Largest difference over the search tolerance (0.2 km/h or 1 %): "
                  f"{worst:.2f} of it.", ""]
    return lines


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--write", default=str(ROOT / "docs" / "nrmm_m113a1.md"))
    parser.add_argument("--compare-scan", action="store_true",
                        help="run every job again with `--scan` (ride searches from 3 km/h) "
                             "and compare every limit")
    args = parser.parse_args()
    lines = ["# NRMM ride and shock curves of the M113A1 (scripts/nrmm_m113a1.py)", "",
             (__doc__ or "").strip(), ""]
    for config in CONFIGS:
        hinted = run(config, args.seeds, args.workers)
        lines += table(config, *hinted)
        if args.compare_scan:
            lines += compared(config, hinted, run(config, args.seeds, args.workers, scan=True))
    Path(args.write).write_text("\n".join(lines) + "\n" + READING)
    print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
