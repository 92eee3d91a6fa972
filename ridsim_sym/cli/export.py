"""`export`: an archive's runs as CSV (the run's provenance as `#` lines, a units row under the
names) or one CF netCDF file, and the case table of a study or NRMM archive."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..io.files import written
from .options import json_option, to_json


def add(sub):
    export = sub.add_parser("export", help="runs of an archive as CSV files (a units row "
                                           "under the names) or one netCDF file")
    export.add_argument("archive")
    export.add_argument("--run", default=None, help="one run id (default: every run)")
    target = export.add_mutually_exclusive_group(required=True)
    target.add_argument("--csv", default=None, metavar="DIR", help="one CSV per run in DIR")
    target.add_argument("--netcdf", default=None, metavar="F.nc",
                        help="one netCDF-4 file, a group per run (the xarray extra)")
    json_option(export)


def cmd_export(args):
    import csv
    from ..io import list_runs, read_result
    from ..io.archive import check_not_an_archive, check_writable
    runs = list_runs(args.archive)
    if args.run is not None and args.run not in runs:
        from ..core.parameters import unknown_name_message
        raise InputError(unknown_name_message("run", args.run, runs))
    chosen = [args.run] if args.run else runs
    study = _study_table(args.archive)
    if not chosen and not study:
        raise InputError(f"archive {args.archive} holds no runs and no case table")
    files = []
    if args.csv is not None:
        folder = Path(args.csv)
        if folder.exists() and not folder.is_dir():
            raise InputError(f"--csv {folder}: is a file, not a folder")
        check_writable(folder / "x.csv", "--csv")
        folder.mkdir(parents=True, exist_ok=True)
        if study and not args.run:           # a study or nrmm archive: its case table too
            files.append(str(_write_case_table(study, folder)))
        for run_id in chosen:
            result = read_result(args.archive, run_id)
            columns = result.columns()
            path = folder / f"{run_id}.csv"
            with written(path) as scratch, open(scratch, "w", newline="") as handle:
                # provenance first, as comment lines (pandas: read_csv(comment="#", header=0,
                # skiprows=[1]) for the names; the units are the row under them)
                for key, value in result.provenance.items():
                    text = value if isinstance(value, str) else json.dumps(value)
                    handle.write(f"# {key}: {' '.join(str(text).split())}\n")
                writer = csv.writer(handle)
                writer.writerow(list(columns))
                writer.writerow([unit for _, unit in columns.values()])
                writer.writerows(np.column_stack([v for v, _ in columns.values()]).tolist())
            files.append(str(path))
    else:
        if not chosen:
            raise InputError(f"archive {args.archive} holds a case table and no runs: export "
                             "it with --csv DIR")
        check_writable(args.netcdf, "--netcdf")
        if Path(args.netcdf).resolve() == Path(args.archive).resolve():
            raise InputError(f"--netcdf {args.netcdf}: is the archive being exported; the "
                             "export would replace it: give another file name")
        check_not_an_archive(args.netcdf, "--netcdf", "a netCDF export")
        with written(args.netcdf) as scratch:    # whole or not at all
            for run_id in chosen:
                read_result(args.archive, run_id).to_xarray().to_netcdf(
                    scratch, mode="a", group=run_id, engine="h5netcdf")
        files.append(str(args.netcdf))
    if args.json:
        print(to_json({"archive": args.archive, "runs": chosen, "written": files}))
        return
    what = (f"{len(chosen)} run{'s' if len(chosen) > 1 else ''}" if chosen
            else f"the case table ({len(study['rows'])} cases)")
    print(f"exported {what} of {args.archive}: " + ", ".join(files))


def _study_table(archive):
    """The case table of a study or nrmm archive (io.read_study), or None for a run archive."""
    from ..io.archive import read_study
    try:
        return read_study(archive)
    except InputError:
        return None


def _write_case_table(study, folder):
    """The case table as CSV (a units row under the names: '-' for labels, the metrics' units
    as their names say them), one row per case."""
    import csv
    from ..io.archive import safe_id
    metrics = sorted({key for row in study["rows"] for key in (row.get("metrics") or {})})
    fixed = ["case", "model", "course", "speed_kmh", "t_end", "status", "error", "wall_s"]
    path = Path(folder) / f"{safe_id(str(study.get('name', 'study')))}_cases.csv"
    suffixes = (("_kmh", "km/h"), ("_s", "s"), ("_g", "g"), ("_w", "W"), ("_m_s2", "m/s^2"),
                ("_rad_s2", "rad/s^2"), ("_m_s175", "m/s^1.75"))
    unit = lambda name: "s" if name == "t_end" else next(
        (u for suffix, u in suffixes if name.endswith(suffix)), "-")
    with written(path) as scratch, open(scratch, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(fixed + metrics)
        writer.writerow([unit(name) for name in fixed + metrics])
        for row in study["rows"]:
            values = row.get("metrics") or {}
            writer.writerow([row.get(key, "") for key in fixed]
                            + [values.get(key, "") for key in metrics])
    return path
