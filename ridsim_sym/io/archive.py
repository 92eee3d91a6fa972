"""HDF5 archive (DESIGN.md layout): /runs/<run_id>/{t, q, qd, qdd, outputs/, modes/}.

Every write is atomic for the whole file: the archive is copied, the run is added to the copy,
the copy is flushed to disk and renamed over the original (os.replace). A process killed at any
moment leaves either the old archive or the new one, never a damaged file. The price is one
file copy per write, which is small for run archives (well under 2 MB per run); sweeps batch
their cases into fewer writes. Writers of one archive take turns (an exclusive lock on a
sidecar `.<name>.lock` around the copy-modify-rename), so concurrent runs into one archive are
all kept. Data sets carry Fletcher-32 checksums: a garbled archive is named as damaged on read.
A run that cannot be written where asked is written beside it (OutputError names the file).
"""
from __future__ import annotations

import json
import os
import re
import shutil
import tempfile
import time
from contextlib import ExitStack, contextmanager
from datetime import datetime, timezone
from pathlib import Path

import h5py
import numpy as np

from .. import __version__
from ..errors import InputError, OutputError
from ..inputs import require_regular
from .result import RunResult

try:
    import fcntl
except ImportError:                   # not POSIX: writers are not serialised
    fcntl = None

FORMAT_VERSION = "2"        # docs/archive_format.md; format 1 archives read the same way
# A study archive rewrites its /study table after every batch: with the free space tracked and
# kept in the file, HDF5 reuses what a deleted table held (without, a 1 365-case band study
# grew to 28 MB of dead tables; 50 rewrites of a small table: 3.9 against 1.6 MB)
FILE_SPACE = {"fs_strategy": "fsm", "fs_persist": True}


@contextmanager
def _atomic(path):
    """The archive at `path`, opened for appending on a copy that replaces it on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with _turn(path):
        scratch = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        try:
            existed = path.exists()
            if existed:
                shutil.copyfile(path, scratch)
            with (h5py.File(scratch, "a") if existed
                  else h5py.File(scratch, "w", **FILE_SPACE)) as archive:
                _stamp_root(archive)
                yield archive
            with open(scratch, "rb+") as handle:
                os.fsync(handle.fileno())
            os.replace(scratch, path)
        finally:
            if scratch.exists():
                scratch.unlink()


@contextmanager
def _sidecar_lock(sidecar: Path, wait=True):
    """An exclusive flock on the file `sidecar`, which exists only while it is held: the holder
    removes it before letting go, and a process that was waiting on the removed file (its lock
    now on a name nobody else can open) sees the name gone or replaced and takes it again.
    Yields the open file; BlockingIOError when `wait` is False and another process holds it."""
    while True:
        handle = open(sidecar, "a+")
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
            try:
                same = os.stat(sidecar).st_ino == os.fstat(handle.fileno()).st_ino
            except FileNotFoundError:
                same = False
        except BaseException:
            handle.close()
            raise
        if same:
            break
        handle.close()                      # the file was removed under us: take the new one
    try:
        yield handle
    finally:
        try:
            sidecar.unlink()                # while still held: nobody else can be inside
        except FileNotFoundError:
            pass
        fcntl.flock(handle.fileno(), fcntl.LOCK_UN)
        handle.close()


@contextmanager
def _turn(path: Path):
    """This process's turn at the read-modify-write of `path`: without it two writers copy the
    same archive and the last rename drops the other's run. The lock file `.<name>.lock` lasts
    only as long as the turn."""
    if fcntl is None:
        yield
        return
    with _sidecar_lock(path.with_name(f".{path.name}.lock")):
        yield


@contextmanager
def job_lock(path, job: str):
    """Hold the archive at `path` for one job (a sweep, an nrmm job, a band study) from start
    to end: an exclusive lock on the sidecar `.<name>.job`, released (and the sidecar removed)
    when the job ends; the lock goes with a process that dies. A second job on the same archive
    is refused in one line naming the job that holds it (the per-write lock, _turn, serialises
    single writes, not jobs: two jobs on one new archive each saw it empty and mixed or dropped
    each other's cases)."""
    if fcntl is None:
        yield
        return
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sidecar = path.with_name(f".{path.name}.job")
    held = ExitStack()
    try:
        lock = held.enter_context(_sidecar_lock(sidecar, wait=False))
    except BlockingIOError:
        try:
            holder = sidecar.read_text().strip()
        except OSError:
            holder = ""
        raise InputError(f"archive {path} is in use by {holder or 'another job'}: wait for it "
                         "to end, or give this job another --out") from None
    with held:
        lock.seek(0)
        lock.truncate()
        lock.write(f"{job} ({command_line or 'ridsim'}, pid {os.getpid()}, since "
                   f"{time.strftime('%H:%M:%S')})")
        lock.flush()
        yield


def _kept(path, fill):
    """fill(archive) on the archive at `path`; if that archive cannot take it (a folder, a file
    that is not HDF5, a read-only place), on a new archive beside it (else in the temporary
    folder), and then OutputError naming that file: what was computed is never dropped."""
    try:
        with _atomic(path) as archive:
            return fill(archive)
    except OSError as error:
        reason = error.strerror or str(error)
    path = Path(path)
    name = f"{path.stem or 'ridsim'}.kept-{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}.h5"
    for folder in (path.parent, Path(tempfile.gettempdir())):
        try:
            with _atomic(folder / name) as archive:
                fill(archive)
        except OSError:
            continue
        raise OutputError(f"could not write {path} ({reason}); what was computed is in "
                          f"{folder / name}")
    raise OutputError(f"could not write {path} ({reason}), nor a copy beside it or in "
                      f"{tempfile.gettempdir()}")


def write_run(path, run_id: str, result, spec: dict | None = None, metrics: dict | None = None,
              modes=None, attrs: dict | None = None, q_static=None, forces=None) -> str:
    """Add one run to the archive at `path` (created if missing); returns the run id used (made
    safe: letters, digits, '-', '_', '.', '+'; never a path). `q_static`: the static
    equilibrium the run started from. `forces`: the run's force path, {"names": [contribution
    labels], "series": {name: (array (n_t, n_c), unit, description)}}, written as
    /runs/<id>/forces/<name> over the dimensions t and contribution."""
    def fill(archive):
        runs = archive.require_group("runs")
        unique = _unique(runs, safe_id(run_id))
        group = runs.create_group(unique)
        _write_run_group(group, result, spec, metrics, modes, attrs)
        if forces is not None:
            _write_forces(group, forces)
        if q_static is not None:
            _dataset(group, "q_static", np.asarray(q_static, dtype=float))
            _describe(group["q_static"], _coordinate_units(result),
                      "static equilibrium on flat ground, by coordinate")
            group["q_static"].dims[0].attach_scale(group["coordinate_names"])
        return unique
    return _kept(path, fill)


def _write_forces(group, forces):
    table = group.create_group("forces")
    _dataset(table, "contribution", np.array(forces["names"], dtype="S"))
    _describe(table["contribution"], "-", "the forces of the run, by label (element and part, "
              "point force, gravity, the velocity terms)")
    table["contribution"].make_scale("contribution")
    for name, (values, unit, description) in forces["series"].items():
        _dataset(table, name, np.asarray(values, dtype=float), compress=True)
        _describe(table[name], unit, description)
        table[name].dims[0].attach_scale(group["t"])
        table[name].dims[1].attach_scale(table["contribution"])


def safe_id(text: str) -> str:
    """`text` as an HDF5 group name that is one level deep and portable."""
    cleaned = re.sub(r"[^A-Za-z0-9_.+-]+", "_", str(text)).strip("._") or "run"
    return cleaned[:200]


def write_report(path, name: str, rows, markdown: str = "") -> str:
    """Add a report (e.g. the validation table) as /reports/<name>: its rows (anything JSON-able)
    and the Markdown text beside it."""
    def fill(archive):
        reports = archive.require_group("reports")
        unique = _unique(reports, name)
        group = reports.create_group(unique)
        group.attrs["rows"] = json.dumps(rows)
        group.attrs["markdown"] = markdown
        return unique
    return _kept(path, fill)


def write_job_rows(path, name: str, digest: str, rows: list) -> None:
    """Replace /jobs/<name> with a job's finished rows (JSON) and the digest of what it is: a
    resumable job that is not a study (`limits --bands`) keeps its progress here."""
    def fill(archive):
        jobs = archive.require_group("jobs")
        if name in jobs:
            del jobs[name]
        group = jobs.create_group(name)
        group.attrs["digest"] = digest
        group.attrs["rows"] = json.dumps(rows)
    _kept(path, fill)


def read_job_rows(path, name: str):
    """(digest, rows) of /jobs/<name>, or None where the archive or the job is not there."""
    if not Path(path).exists():
        return None
    with _reading(path) as archive:
        check_layout(archive, path)
        group = archive.get(f"jobs/{name}")
        if group is None:
            return None
        rows = json.loads(group.attrs["rows"])
        if not isinstance(rows, list):
            raise InputError(f"archive {path} is damaged at /jobs/{name}: its rows")
        return str(group.attrs["digest"]), rows


def write_table(path, name: str, tables: dict, describe, attrs: dict) -> str:
    """Replace /<name> with one group per table ({table: [row dicts of one set of keys]}): a
    data set per column (numbers as float with NaN for None, lists as 2-D, text as strings),
    each with the units and description that `describe(column)` gives; `attrs` on /<name>."""
    def fill(archive):
        if name in archive:
            del archive[name]
        top = archive.create_group(name)
        for key, value in attrs.items():
            top.attrs[key] = value
        for table, rows in tables.items():
            group = top.create_group(table)
            for column in (rows[0] if rows else {}):
                values = [row[column] for row in rows]
                sample = next((v for v in np.ravel(values) if v is not None), "")
                if isinstance(sample, str):
                    data = np.array([json.dumps(v) if isinstance(v, list) else (v or "")
                                     for v in values], dtype=h5py.string_dtype())
                else:
                    data = np.array([[np.nan if x is None else x for x in v]
                                     if isinstance(v, list) else (np.nan if v is None else v)
                                     for v in values], dtype=float)
                _describe(_dataset(group, column, data), *describe(column))
        return name
    return _kept(path, fill)


def check_target(path, option="--out"):
    """Fail before any work (InputError) if `path` cannot take an archive: empty, a folder, a
    file that is not HDF5, or a place that cannot be written."""
    check_writable(path, option)
    path = Path(path)
    if path.exists():
        require_regular(path, f"{option} archive")
    if path.exists() and not h5py.is_hdf5(path):
        raise InputError(f"{option} {path}: the file exists and is not an HDF5 archive")


ARCHIVE_SUFFIXES = (".h5", ".hdf5")


def check_archive_name(path, option="--out"):
    """An archive's name ends in .h5 or .hdf5: a figure's, a report's or a CSV's name given as
    an archive would have the derived output written over the archive beside it (the figure,
    the Markdown report and the CSV take the archive's name with their own suffix)."""
    if Path(path).suffix.lower() not in ARCHIVE_SUFFIXES:
        raise InputError(f"{option} {path}: an archive's name must end in "
                         f"{' or '.join(ARCHIVE_SUFFIXES)} (its figure, report and CSV are "
                         "written beside it under their own suffixes)")


def check_not_an_archive(path, option, what):
    """InputError if `path` is an existing ridsim archive (HDF5 with runs, a study or reports):
    a derived output (`what`: matrices, a netCDF export) is never written over one."""
    path = Path(path)
    if not (path.is_file() and h5py.is_hdf5(path)):
        return
    try:
        with h5py.File(path, "r") as archive:
            held = [name for name in ("runs", "study", "reports", "nrmm") if name in archive]
    except OSError:
        return
    if held:
        raise InputError(f"{option} {path}: is a ridsim archive (it holds {', '.join(held)}); "
                         f"{what} is never written over one: give another file name")


def check_writable(path, option):
    """InputError unless a file can be written at `path` (its folder may not exist yet)."""
    if not str(path).strip():
        raise InputError(f"{option}: the path is empty")
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{option} {path}: is a folder, not a file")
    folder = path.parent
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    if not folder.is_dir():
        raise InputError(f"{option} {path}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK) or (path.exists()
                                                     and not os.access(path, os.W_OK)):
        raise InputError(f"{option} {path}: cannot write there (permission denied)")


def list_runs(path) -> list[str]:
    with _reading(path) as archive:
        check_layout(archive, path)
        return sorted(archive["runs"].keys()) if "runs" in archive else []


_CHECKED: set = set()          # (path, inode, size, mtime) of archives found whole
STUDY_ATTRS = ("name", "digest", "parameters", "metrics", "cases_total")
TABLE_COLUMNS = ("case", "model", "course", "status", "error", "applied", "speed_kmh", "t_end",
                 "wall_s")
RUN_SETS = ("t", "q", "qd", "qdd", "coordinate_names")


@contextmanager
def _memory_bound(extra: int):
    """While an untrusted archive is read, allocations beyond what the process holds plus
    `extra` and a gigabyte fail (HDF5 then reports an error) instead of succeeding lazily and
    bringing the kernel's out-of-memory killer: a garbled size field deep in a file's metadata
    (a chunk's, a heap's) is not all checked by the shapes. Linux only; elsewhere unbounded."""
    try:
        import resource
        with open("/proc/self/statm") as statm:
            held = int(statm.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        bound = held + extra + (1 << 30)
        if hard != resource.RLIM_INFINITY:
            bound = min(bound, hard)
        if soft != resource.RLIM_INFINITY and soft < bound:
            yield
            return
        resource.setrlimit(resource.RLIMIT_AS, (bound, hard))
    except (ImportError, OSError, ValueError):
        yield
        return
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def check_layout(archive, path):
    """InputError naming the first damage of an open archive, before any of it is used (an
    archive is untrusted input: a garbled byte, or an edited layout, gave internal errors
    deep in report, export and a resumed sweep, or passed unseen): every data set reads whole
    (a compressed chunk's checksum and filter fail on garbage), /study is a group with its
    attributes and equal-length columns, and every run a group with its series. A file this
    process has checked and that has not changed since (same inode, size and time) is not read
    again: export and report ask list_runs and read_study of one archive in turn."""
    stat = os.stat(path)
    key = (str(Path(path).resolve()), stat.st_ino, stat.st_size, stat.st_mtime_ns)
    if key in _CHECKED:
        return

    def damaged(where, what):
        raise InputError(f"archive {path} is damaged at {where}: {what}; move it aside (it is "
                         "not used) and run again")

    current = ["/"]
    # a garbled size field can claim terabytes, and reading it would take the machine's memory
    # (the process killed): nothing in an archive decompresses to more than this
    budget = 64 * max(os.path.getsize(path), 1) + (64 << 20)

    def attributes(item):
        for key in item.attrs:
            if item.attrs.get_id(key).get_storage_size() > budget:
                raise ValueError(f"attribute {key} claims more bytes than the file could hold")
        dict(item.attrs.items())                      # attributes have no checksum: decode all

    def read(name, item):
        current[0] = "/" + name
        attributes(item)
        if isinstance(item, h5py.Dataset):
            if item.size * item.dtype.itemsize > budget:
                raise ValueError(f"a data set of shape {item.shape} is more than the file "
                                 "could hold")
            item[()]
        elif not isinstance(item, h5py.Group):         # a committed datatype: never written
            raise ValueError("an object that is neither a group nor a data set")

    try:
        with _memory_bound(budget):
            attributes(archive)
            archive.visititems(read)
    except (OSError, KeyError, ValueError, RuntimeError, TypeError, MemoryError) as error:
        damaged(current[0], error)
    if "study" in archive:
        study = archive["study"]
        if not isinstance(study, h5py.Group):
            damaged("/study", "a data set where the case table's group should be")
        missing = [key for key in STUDY_ATTRS if key not in study.attrs]
        if missing:
            damaged("/study", f"no {', '.join(missing)} attribute")
        if "case" in study:
            lengths = {}
            for key in TABLE_COLUMNS:
                if not isinstance(study.get(key), h5py.Dataset) or study[key].ndim != 1:
                    damaged(f"/study/{key}", "the column is missing or not one-dimensional")
                lengths[key] = study[key].shape[0]
            for folder in ("parameters", "metrics"):
                if not isinstance(study.get(folder), h5py.Group):
                    damaged(f"/study/{folder}", "the group of columns is missing")
                lengths.update({f"{folder}/{k}": v.shape[0] if isinstance(v, h5py.Dataset)
                                and v.ndim == 1 else -1 for k, v in study[folder].items()})
            if len(set(lengths.values())) > 1:
                damaged("/study", "its columns differ in length "
                        f"({', '.join(f'{k} {n}' for k, n in lengths.items())})")
    if "runs" in archive:
        runs = archive["runs"]
        if not isinstance(runs, h5py.Group):
            damaged("/runs", "a data set where the runs' group should be")
        for run_id, run in runs.items():
            if not isinstance(run, h5py.Group):
                damaged(f"/runs/{run_id}", "a data set where a run's group should be")
            for key in RUN_SETS:
                if not isinstance(run.get(key), h5py.Dataset):
                    damaged(f"/runs/{run_id}/{key}", "missing")
            for key in ("outputs", "metrics"):
                if not isinstance(run.get(key), h5py.Group):
                    damaged(f"/runs/{run_id}/{key}", "missing")
            for name, output in run["outputs"].items():
                if not isinstance(output, h5py.Dataset):
                    damaged(f"/runs/{run_id}/outputs/{name}", "not a data set")
    _CHECKED.add(key)


def read_run(path, run_id: str) -> dict:
    """A run as plain Python/numpy: t, q, qd, qdd, coordinate names, outputs, metrics, modes, attrs."""
    with _reading(path) as archive:
        if "runs" not in archive or run_id not in archive["runs"]:
            raise InputError(f"archive {path} has no run {run_id!r}")
        group = archive["runs"][run_id]
        run = {name: group[name][()] for name in ("t", "q", "qd", "qdd")}
        run["coordinate_names"] = [s.decode() for s in group["coordinate_names"][()]]
        run["outputs"] = {name: ds[()] for name, ds in group["outputs"].items()}
        run["attrs"] = {key: _decode(value) for key, value in group.attrs.items()}
        run["metrics"] = {key: _decode(value) for key, value in group["metrics"].attrs.items()}
        # format 2's units and descriptions (q's units are one per coordinate); "-" in format 1
        q_units = group["q"].attrs.get("units", ["-"] * len(run["coordinate_names"]))
        run["described"] = {name: (str(unit), "") for name, unit in
                            zip(run["coordinate_names"], q_units)}
        run["described"].update({name: (str(ds.attrs.get("units", "-")),
                                        str(ds.attrs.get("description", "")))
                                 for name, ds in group["outputs"].items()})
        if "modes" in group:
            modes = group["modes"]
            run["modes"] = {name: modes[name][()] for name in modes}
            run["modes"]["dominant"] = [s.decode() for s in run["modes"]["dominant"]]
            run["modes"]["coordinate_names"] = [s.decode()
                                                for s in run["modes"]["coordinate_names"]]
            run["modes"]["stiffness"] = modes.attrs["stiffness"]
        if "forces" in group:
            forces = group["forces"]
            run["forces"] = {"names": [s.decode() for s in forces["contribution"][()]],
                             **{name: ds[()] for name, ds in forces.items()
                                if name != "contribution"},
                             "units": {name: str(ds.attrs.get("units", "-"))
                                       for name, ds in forces.items() if name != "contribution"}}
    return run


def _dataset(group, name, data, compress=False):
    """A data set with a Fletcher-32 checksum (and gzip for the large ones); HDF5 keeps
    checksums on chunked data sets of fixed-size elements only (not empty ones, not
    variable-length strings)."""
    data = np.asarray(data)
    if data.size == 0 or data.dtype.kind == "O":
        return group.create_dataset(name, data=data)
    options = {"compression": "gzip", "compression_opts": 4, "shuffle": True} if compress else {}
    return group.create_dataset(name, data=data, fletcher32=True, **options)


MODE_SETS = (("f_hz", "Hz", "undamped natural frequencies, ascending"),
             ("shapes", "-", "mode shapes by column, mass-normalised (phi^T M phi = 1, M in "
                             "the coordinates' units)"),
             ("damped_f_hz", "Hz", "damped natural frequencies of the oscillatory modes"),
             ("damping_ratio", "-", "their damping ratios"),
             ("modal_damping_ratio", "-", "each undamped mode's damping ratio, "
                                          "phi_k^T C phi_k / (2 omega_k)"),
             ("dominant", "-", "coordinate holding the largest share of each mode's energy"),
             ("coordinate_names", "-", "the shapes' rows"))
def _describe(dataset, units, description):
    """The data set's `units` (one per column where columns differ) and `description`."""
    dataset.attrs["units"] = units if isinstance(units, str) else np.array(
        units, dtype=h5py.string_dtype())
    dataset.attrs["description"] = description


def _coordinate_units(result):
    return [result.described.get(name, ("-", ""))[0] for name in result.coordinate_names]


def newest_run(path) -> str:
    """The id of the run written last (its `written_utc`; an archive of an earlier version has
    none: the last id in order)."""
    runs = list_runs(path)
    if not runs:
        raise InputError(f"archive {path} holds no runs")
    with _reading(path) as archive:
        stamps = [(str(archive["runs"][r].attrs.get("written_utc", "")), k, r)
                  for k, r in enumerate(runs)]
    return max(stamps)[2]


def read_result(path, run_id: str | None = None):
    """A run of the archive (the newest without `run_id`) as an io.result.RunResult (units and
    descriptions from format 2's data sets; "-" for a format 1 run): for `.to_dataframe()`,
    `.to_xarray()`, `.columns()`."""
    run_id = newest_run(path) if run_id is None else run_id
    run = read_run(path, run_id)
    attrs = run["attrs"]
    info = {row["name"]: {key: row[key] for key in ("unit", "default", "lower", "upper",
                                                    "description")}
            for row in read_parameter_table(path, run_id) if row["unit"] != "?"}
    typed = lambda key, kind, default: _typed(attrs, key, kind, default, path, run_id)
    return RunResult(run["t"], run["q"], run["qd"], run["qdd"], run["coordinate_names"],
                  run["outputs"], typed("parameters", dict, {}), typed("solver_stats", dict, {}),
                  typed("wall_s", (int, float), 0.0), typed("status", str, "ok"),
                  typed("message", str, ""), run["described"], info,
                  run_provenance(path, run_id, run))


def _typed(attrs, key, kind, default, path, run_id):
    """A run attribute of the kind it is written as; one of another kind is damage (an
    attribute has no checksum: a garbled byte turns a JSON table into a string)."""
    value = attrs.get(key, default)
    if isinstance(value, bool) or not isinstance(value, kind):
        raise InputError(f"archive {path} is damaged at /runs/{run_id}: its attribute {key} "
                         f"is not what it is written as; move it aside (it is not used) and "
                         "run again")
    return value


def run_provenance(path, run_id, run=None) -> dict:
    """Where a run comes from, as its archive records it: the library, its dependencies'
    versions and checkout, the command, the vehicle, MODEL and models, course, speed, solver,
    metrics and natural frequencies, and the fit of a calibrated vehicle (`ridsim
    calibrate`'s [calibration] table)."""
    run = run or read_run(path, run_id)
    attrs = run["attrs"]
    with _reading(path) as archive:
        root = {key: _decode(value) for key, value in archive.attrs.items()}
    spec = _typed(attrs, "vehicle_spec", dict, {}, path, run_id)
    for key, kind in (("course", (dict, str)), ("speed_kmh", (int, float, str)),
                      ("solver_stats", dict)):
        _typed(attrs, key, kind, "" if kind != dict else {}, path, run_id)
    out = {"source": f"ridsim_sym {root.get('library_version', '?')}", "run_id": run_id,
           "history": root.get("command", ""), "git_describe": root.get("git_describe", ""),
           "versions": root.get("versions", {}), "created": attrs.get("written_utc", ""),
           "vehicle": spec.get("name", ""), "model": spec.get("model", ""),
           "wheel_model": spec.get("wheel", ""), "track_model": spec.get("track", ""),
           "course": attrs.get("course", ""), "speed_kmh": attrs.get("speed_kmh", ""),
           "solver": attrs.get("solver_stats", {}), "metrics": run.get("metrics", {}),
           "calibration": spec.get("calibration", {})}
    if run.get("modes") is not None and "f_hz" in run["modes"]:
        out["natural_frequencies_hz"] = [float(f) for f in run["modes"]["f_hz"]]
    return {key: value for key, value in out.items() if value not in ("", {}, None)}


def open_run(path, run_id: str | None = None):
    """A run of the archive (the newest without `run_id`) as an xarray Dataset (the xarray
    extra)."""
    return read_result(path, run_id).to_xarray()


def _write_run_group(group, result, spec, metrics, modes, attrs):
    """One run: `t` is the dimension scale of every series and `coordinate_names` of the
    coordinate axis; every data set has `units` and `description` (format 2)."""
    group.attrs["format_version"] = FORMAT_VERSION
    group.attrs["written_utc"] = datetime.now(timezone.utc).isoformat()    # which is newest
    _dataset(group, "t", result.t, compress=True)
    _describe(group["t"], "s", "time from the start of the run")
    group["t"].make_scale("t")
    _dataset(group, "coordinate_names", np.array(result.coordinate_names, dtype="S"))
    _describe(group["coordinate_names"], "-", "names of the generalised coordinates")
    group["coordinate_names"].make_scale("coordinate")
    units = _coordinate_units(result)
    for name, rate, description in result.SERIES:
        _dataset(group, name, getattr(result, name), compress=True)
        _describe(group[name], [f"{u}{rate}" for u in units], f"{description}, by time and "
                  "coordinate (columns: coordinate_names)")
        group[name].dims[0].attach_scale(group["t"])
        if group[name].ndim == 2:
            group[name].dims[1].attach_scale(group["coordinate_names"])
    outputs = group.create_group("outputs")
    for name, values in result.outputs.items():
        _dataset(outputs, name, values, compress=True)
        unit, description = result.described.get(name, ("-", ""))
        _describe(outputs[name], unit, description)
        outputs[name].dims[0].attach_scale(group["t"])
    group.attrs["status"] = result.status
    group.attrs["message"] = result.message
    group.attrs["wall_s"] = result.wall_s
    group.attrs["solver_stats"] = json.dumps(result.stats)
    group.attrs["parameters"] = json.dumps(result.parameters)
    if result.parameter_info:
        _write_parameter_table(group.create_group("parameter_table"), result)
    group.attrs["vehicle_spec"] = json.dumps(spec or {})
    for key, value in (attrs or {}).items():
        group.attrs[key] = value if isinstance(value, (int, float, str)) else json.dumps(value)
    table = group.create_group("metrics")
    for key, value in (metrics or {}).items():
        table.attrs[key] = np.nan if value is None else value   # NaN marks "not computed"
    if modes is not None:
        m = group.create_group("modes")
        for name, unit, description in MODE_SETS:
            if getattr(modes, name) is None:          # (not computed for these modes)
                continue
            _dataset(m, name, getattr(modes, name) if name not in ("dominant", "coordinate_names")
                     else np.array(getattr(modes, name), dtype="S"))
            _describe(m[name], unit, description)
        m.attrs["stiffness"] = modes.stiffness
        _mode_dimensions(m)


def _mode_dimensions(m):
    """Named dimensions for the modes' data sets (xarray and netCDF readers saw phony_dim_*):
    `mode` (1..N, the undamped modes: f_hz, modal_damping_ratio, dominant, the shapes'
    columns), `pole` (the damped oscillatory poles) and the shapes' rows, coordinate_names."""
    for scale, members in (("mode", ("f_hz", "modal_damping_ratio", "dominant")),
                           ("pole", ("damped_f_hz", "damping_ratio"))):
        lengths = [m[k].shape[0] for k in members if k in m]
        if not lengths:
            continue
        _dataset(m, scale, np.arange(1, lengths[0] + 1, dtype=np.int64))
        _describe(m[scale], "1", f"{scale} number")
        m[scale].make_scale(scale)
        for key in members:
            if key in m and m[key].shape[0] == lengths[0]:
                m[key].dims[0].attach_scale(m[scale])
    if "coordinate_names" in m:
        m["coordinate_names"].make_scale("coordinate")
        if "shapes" in m and m["shapes"].ndim == 2:
            m["shapes"].dims[0].attach_scale(m["coordinate_names"])
            if "mode" in m and m["shapes"].shape[1] == m["mode"].shape[0]:
                m["shapes"].dims[1].attach_scale(m["mode"])


# the parameter table's columns: (name, kind, units, description); one row per parameter
PARAMETER_COLUMNS = (("name", "S", "-", "parameter name (--set NAME=VALUE, studies)"),
                     ("value", "f", "unit", "the value this run used"),
                     ("unit", "S", "-", "its unit (SI)"),
                     ("default", "f", "unit", "the vehicle file's value"),
                     ("lower", "f", "unit", "lower end of the valid range"),
                     ("upper", "f", "unit", "upper end of the valid range"),
                     ("description", "S", "-", "what it is"))


def _write_parameter_table(group, result):
    """One column data set per field (PARAMETER_COLUMNS), rows in the parameter vector's order;
    the numeric columns' units are the `unit` column's (one per row)."""
    names = list(result.parameter_info)
    info = result.parameter_info
    row_units = [info[n]["unit"] for n in names]
    columns = {"name": names, "value": [result.parameters[n] for n in names], "unit": row_units,
               **{key: [info[n][key] for n in names] for key in ("default", "lower", "upper")},
               "description": [info[n]["description"] for n in names]}
    for name, kind, units, description in PARAMETER_COLUMNS:
        data = (np.array(columns[name], dtype=h5py.string_dtype()) if kind == "S"
                else np.array(columns[name], dtype=float))
        _dataset(group, name, data)
        _describe(group[name], row_units if units == "unit" else units, description)
    group["name"].make_scale("name")              # xarray: the table's dimension is `name`
    for name, *_ in PARAMETER_COLUMNS[1:]:
        group[name].dims[0].attach_scale(group["name"])


def read_parameter_table(path, run_id: str) -> list[dict]:
    """The run's parameters as rows {name, value, unit, default, lower, upper, description}; a
    run written before the table existed gives its values only (unit "?", NaN for the rest)."""
    with _reading(path) as archive:
        if "runs" not in archive or run_id not in archive["runs"]:
            raise InputError(f"archive {path} has no run {run_id!r}")
        group = archive["runs"][run_id]
        if "parameter_table" not in group:
            values = json.loads(group.attrs.get("parameters", "{}"))
            return [{"name": n, "value": v, "unit": "?", "default": np.nan, "lower": np.nan,
                     "upper": np.nan, "description": ""} for n, v in values.items()]
        table = group["parameter_table"]
        columns = {name: [v.decode() if isinstance(v, bytes) else str(v) if kind == "S"
                          else float(v) for v in table[name][()]]
                   for name, kind, _, _ in PARAMETER_COLUMNS}
    return [dict(zip(columns, row)) for row in zip(*columns.values())]


def _stamp_root(archive):
    """Format, creation time and provenance: what wrote the archive, with which versions and
    command (no path of the user's machine but what the command itself names)."""
    archive.attrs.setdefault("format_version", FORMAT_VERSION)
    archive.attrs.setdefault("created", datetime.now(timezone.utc).isoformat())
    archive.attrs["library_version"] = __version__
    archive.attrs["modified"] = datetime.now(timezone.utc).isoformat()
    for key, value in provenance().items():
        archive.attrs[key] = value


_PROVENANCE: dict = {}


def provenance() -> dict:
    """{git_describe, casadi/numpy/scipy/h5py/sksundae versions, command}, found once."""
    if not _PROVENANCE:
        import casadi
        import scipy
        versions = {"casadi": casadi.__version__, "numpy": np.__version__,
                    "scipy": scipy.__version__, "h5py": h5py.__version__}
        try:
            from importlib.metadata import version
            versions["scikit-sundae"] = version("scikit-sundae")
        except Exception:                          # not installed: no CVODE to record
            pass
        _PROVENANCE["versions"] = json.dumps(versions)
        _PROVENANCE["git_describe"] = _git_describe()
    _PROVENANCE["command"] = command_line
    return dict(_PROVENANCE)


command_line = ""       # set by the CLI: the command as typed (ridsim ...)


def _git_describe() -> str:
    """`git describe --always --dirty` of the package's checkout, or "" (an installed copy)."""
    import subprocess
    try:
        run = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True,
                             text=True, timeout=5, cwd=Path(__file__).resolve().parents[2])
    except (OSError, subprocess.TimeoutExpired):
        return ""
    return run.stdout.strip() if run.returncode == 0 else ""


def _unique(runs, run_id):
    candidate, k = run_id, 1
    while candidate in runs:
        k += 1
        candidate = f"{run_id}-{k}"
    return candidate


@contextmanager
def _reading(path):
    """The archive at `path` for reading; a file that is not one, or whose checksums fail (a
    garbled archive), is an InputError naming it."""
    require_regular(path, "archive")
    try:
        archive = h5py.File(path, "r")
    except OSError as error:
        raise InputError(f"cannot read archive {path}: {error}") from None
    try:
        with archive:
            yield archive
    except (OSError, KeyError, ValueError, RuntimeError, TypeError) as error:  # garbled text, types
        raise InputError(f"archive {path} is damaged: {error}") from None


def _decode(value):
    if isinstance(value, bytes):
        value = value.decode()
    if isinstance(value, str) and value[:1] in "{[":
        try:
            return json.loads(value)
        except json.JSONDecodeError:
            return value
    return value.item() if isinstance(value, np.generic) else value


# -- study archives: /study holds the case table, /runs/case-NNNN each case's run ------------

def write_study_rows(path, study, cases, rows, dropped=()):
    """Record finished cases (rows from study.run_batch) in the study archive at `path`: the
    case table under /study is rewritten with them merged in, their runs go under /runs; the
    cases `dropped` (a retried NRMM search's runs that its new search did not repeat) go."""
    try:
        _write_study_rows(path, study, cases, rows, dropped)
    except OSError as error:            # a full disk, a read-only place: the archive as it was
        raise OutputError(f"could not write {path} ({error.strerror or error}): the cases it "
                          f"recorded before are intact and these {len(rows)} are not; make "
                          "room, then the same command resumes the job") from None


def _write_study_rows(path, study, cases, rows, dropped):
    by_case = {case["case"]: case for case in cases}
    with _atomic(path) as archive:
        try:
            table = _read_table(archive["study"]) if "study" in archive else []
        except (OSError, KeyError) as error:
            raise InputError(f"study archive {path} is damaged ({error}): move it aside to "
                             "start the study afresh") from None
        if "study" in archive:
            del archive["study"]
        group = archive.create_group("study")
        for key, value in (("name", study.name), ("description", study.description),
                           ("digest", study.digest()), ("source", study.source),
                           ("vehicle", study.vehicle), ("method", study.method)):
            group.attrs[key] = value
        group.attrs["parameters"] = json.dumps(study.parameters)
        group.attrs["metrics"] = json.dumps(list(study.metrics))
        text, spec = study.vehicle_record()        # the archive is complete without the file
        group.attrs["vehicle_file_text"] = text
        group.attrs["vehicle_spec"] = json.dumps(spec)
        group.attrs["cases_total"] = len(cases)
        runs = archive.require_group("runs")
        rerun = {row["case"] for row in rows}            # a retried case replaces its row
        table = [r for r in table if r["case"] not in rerun | set(dropped)]
        for case in dropped:
            runs.pop(f"case-{case:04d}", None)
        for row in rows:
            case = by_case[row["case"]]
            table.append({"case": row["case"], "model": case["model"] or "",
                          "course": case["course"], "speed_kmh": case["speed_kmh"],
                          "t_end": case["t_end"], "status": row["status"], "error": row["error"],
                          "wall_s": row["wall_s"], "point": case["point"],
                          "applied": row["applied"], "metrics": row["metrics"]})
            if row["result"] is not None:
                run_id = f"case-{row['case']:04d}"
                if run_id in runs:
                    del runs[run_id]
                _write_run_group(runs.create_group(run_id), row["result"], row.get("spec"),
                                 row["metrics"], None, {"case": row["case"]})
        _write_table(group, sorted(table, key=lambda r: r["case"]), study)


def read_study(path) -> dict:
    """The study archive's case table: {name, description, digest, parameters, metrics,
    cases_total, rows: [{case, model, course, speed_kmh, t_end, status, error, wall_s, point,
    applied, metrics}]}."""
    with _reading(path) as archive:
        if "study" not in archive:
            raise InputError(f"{path} is not a study archive (no /study group)")
        check_layout(archive, path)
        group = archive["study"]
        info = {key: _decode(value) for key, value in group.attrs.items()}
        info["rows"] = _read_table(group)
    return info


def remove_stale_scratch(path):
    """Delete scratch copies left by a writer that was killed (its process is gone)."""
    path = Path(path)
    for scratch in path.parent.glob(f".{path.name}.*.tmp"):
        pid = scratch.name[len(path.name) + 2:-4]
        if pid.isdigit() and not Path(f"/proc/{pid}").exists():
            scratch.unlink(missing_ok=True)


def _write_table(group, table, study):
    text = lambda values: np.array([(v or "").encode() for v in values], dtype=h5py.string_dtype())
    _dataset(group, "case", np.array([r["case"] for r in table], dtype=np.int64))
    for key in ("model", "course", "status", "error"):
        _dataset(group, key, text([r[key] for r in table]))
    for key in ("speed_kmh", "t_end", "wall_s"):
        _dataset(group, key, np.array([r[key] for r in table], dtype=float))
    _dataset(group, "applied", text([json.dumps(r["applied"]) for r in table]))
    parameters = group.create_group("parameters")
    for pattern in study.parameters:
        _dataset(parameters, pattern, np.array([r["point"][pattern] for r in table]))
    metrics = group.create_group("metrics")
    for name in study.metrics:
        values = [r["metrics"].get(name) for r in table]
        _dataset(metrics, name, np.array([np.nan if v is None else v for v in values],
                                         dtype=float))


def _read_table(group) -> list[dict]:
    if "case" not in group:
        return []
    column = lambda key: group[key][()]
    text = lambda key: [v.decode() if isinstance(v, bytes) else str(v) for v in column(key)]
    cases = column("case")
    columns = {key: text(key) for key in ("model", "course", "status", "error", "applied")}
    numbers = {key: column(key) for key in ("speed_kmh", "t_end", "wall_s")}
    points = {name: ds[()] for name, ds in group["parameters"].items()}
    metrics = {name: ds[()] for name, ds in group["metrics"].items()}
    rows = []
    for i, case in enumerate(cases):
        rows.append({"case": int(case), "model": columns["model"][i] or None,
                     "course": columns["course"][i], "speed_kmh": float(numbers["speed_kmh"][i]),
                     "t_end": float(numbers["t_end"][i]), "status": columns["status"][i],
                     "error": columns["error"][i], "wall_s": float(numbers["wall_s"][i]),
                     "point": {k: float(v[i]) for k, v in points.items()},
                     "applied": json.loads(columns["applied"][i]),
                     "metrics": {k: (None if np.isnan(v[i]) else float(v[i]))
                                 for k, v in metrics.items()}})
    return rows
