"""Property-based fuzzing of what a user hands the library: vehicle files, course CSVs, course
names, seeds, study files, archives and command lines, mutated by hypothesis from valid ones.
Every input must end in one of two ways: refused with one clear InputError line (exit 2), or
accepted and sane (a vehicle that settles with finite, positive natural frequencies; a course
that the real `prepare` builds a model on, on CasADi's VM; a study that runs; an archive that
reads). A traceback (any other exception), a hang (60 s) or a signal (the process dies) fails
the test.

`make test` runs each target on two samples (RIDSIM_FUZZ_EXAMPLES each, default 12): a fixed
one, the same inputs every run, and the day's, seeded by the date (a failure prints the seed;
RIDSIM_FUZZ_SEED=N reproduces it). `make fuzz` runs 625 new ones per target (5 000) from a fresh
seed it prints with the outcome counts (RIDSIM_FUZZ_SEED=N draws the same again)."""
import csv
import datetime
import math
import os
import signal
from collections import Counter
from contextlib import contextmanager

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from ridsim_sym.cli import main, one_line  # noqa: E402
from ridsim_sym.errors import InputError, SolveError  # noqa: E402
from test_study import STUDY  # noqa: E402
from test_vehicle_files import SMALL  # noqa: E402

EXAMPLES = int(os.environ.get("RIDSIM_FUZZ_EXAMPLES", "12"))
# make test: a fixed sample and the day's (seeded by the date, RIDSIM_FUZZ_SEED to reproduce);
# make fuzz (RIDSIM_FUZZ_RANDOM=1): new inputs every run (a failure prints the input)
RANDOM = os.environ.get("RIDSIM_FUZZ_RANDOM") == "1"
SEED = int(os.environ.get("RIDSIM_FUZZ_SEED") or (
    int.from_bytes(os.urandom(4), "big") if RANDOM else datetime.date.today().strftime("%Y%m%d")))
SAMPLES = ["seeded"] if RANDOM else ["fixed", "daily"]
HANG_S = 60
OUTCOMES: Counter = Counter()
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=not RANDOM, database=None,
                suppress_health_check=list(HealthCheck))


def sampled(sample):
    """The decorators that make a @given test draw `sample`: the fixed inputs, the day's
    (seeded), or (make fuzz) fresh ones."""
    def decorate(test):
        if sample == "fixed":
            return settings(FUZZ, derandomize=True)(test)
        return hypothesis.seed(SEED)(settings(FUZZ, derandomize=False)(test))
    return decorate


def run_sample(sample, test):
    """Run the sampled test; a failure says how to draw the same inputs again."""
    try:
        sampled(sample)(test)()
    except BaseException:
        print(f"\nfuzz sample {sample!r} failed: RIDSIM_FUZZ_SEED={SEED} draws it again"
              if sample != "fixed" else f"\nfuzz sample {sample!r} failed")
        raise


@pytest.fixture(scope="module", autouse=True)
def report():
    yield
    print(f"\nfuzz outcomes (seed {SEED}):", dict(sorted(OUTCOMES.items())))


@pytest.fixture(scope="module")
def small_file(tmp_path_factory):
    """The small two-axle vehicle as a file, for the targets that build a model with it."""
    path = tmp_path_factory.mktemp("small") / "small.toml"
    path.write_text(SMALL)
    return path


def prepared(vehicle, course, **options):
    """The real `prepare` of a run on `course` (CasADi's VM: no compile): the course loads,
    passes the vehicle's relief check and becomes the model's terrain."""
    from ridsim_sym import pipeline
    case = pipeline.prepare(str(vehicle), course, speed_kmh=10.0, compile_c=False, **options)
    assert np.all(np.isfinite(case.p))
    assert np.all(np.isfinite(case.course.x)) and np.all(np.diff(case.course.x) > 0)


class Hang(Exception):
    pass


@contextmanager
def bounded(seconds=HANG_S):
    def alarm(*_):
        raise Hang(f"no answer in {seconds} s")
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def classify(target, attempt):
    """Run `attempt()`: InputError -> "refused", a return -> "accepted"; anything else fails."""
    with bounded():
        try:
            attempt()
        except InputError as error:
            assert len(one_line(error).splitlines()) == 1 and str(error).strip()
            OUTCOMES[f"{target}: refused"] += 1
            return
    OUTCOMES[f"{target}: accepted"] += 1


# -- values a mutation puts in place of a valid one -----------------------------------------
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**20, 10**20),
                    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1.0, 0.5, 2.0, 1e6]))
scalars = st.one_of(numbers, st.booleans(), st.text(max_size=12),
                    st.sampled_from(["vertical", "none", "rigid", "2", "point", "I", "../x"]))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(min_size=1, max_size=8), inner,
                                                 max_size=3)), max_leaves=6)


def paths(tree, prefix=()):
    """Every (path, value) in a parsed TOML tree."""
    yield prefix, tree
    items = tree.items() if isinstance(tree, dict) else enumerate(tree) \
        if isinstance(tree, list) else ()
    for key, value in items:
        yield from paths(value, prefix + (key,))


def mutated(tree, choice, value, action):
    """A copy of `tree` with the node at path `choice` replaced, deleted, or given a new key."""
    import copy
    tree = copy.deepcopy(tree)
    if not choice:
        return tree
    parent = tree
    for key in choice[:-1]:
        parent = parent[key]
    last = choice[-1]
    if action == "delete" and isinstance(parent, dict):
        del parent[last]
    elif action == "add" and isinstance(parent[last], dict):
        parent[last]["fuzz_key"] = value
    else:
        parent[last] = value
    return tree


def edited(tree, edits):
    """`tree` after the (path, (action, value)) edits in turn; an edit whose path an earlier
    one removed is skipped."""
    for choice, (action, value) in edits:
        try:
            tree = mutated(tree, choice, value, action)
        except (KeyError, IndexError, TypeError):
            continue
    return tree


def toml(value, top=True) -> str:
    """A TOML writer for the trees above: inline tables and arrays (valid TOML 1.0)."""
    key = lambda k: '"' + str(k).replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, dict) and top:
        return "".join(f"{key(k)} = {toml(v, False)}\n" for k, v in value.items())
    if isinstance(value, dict):
        return "{" + ", ".join(f"{key(k)} = {toml(v, False)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(toml(v, False) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") \
            if math.isinf(value) else repr(value)
    if isinstance(value, int):
        return str(value)
    return key(value)


def tomllib_tree(text):
    import tomllib
    return tomllib.loads(text)


VEHICLE = tomllib_tree(SMALL)
VEHICLE_PATHS = [p for p, _ in paths(VEHICLE) if p]
STUDY_TREE = tomllib_tree(STUDY)
STUDY_PATHS = [p for p, _ in paths(STUDY_TREE) if p]
mutation = st.tuples(st.sampled_from(["replace", "delete", "add"]), values)
PROBLEM = """
name = "fuzz"
vehicle = "small.toml"
[[variables]]
name = "rate"
parameters = "susp?_k"
scale = [0.5, 2.0]
[[variables]]
name = "damping"
parameters = ["susp1_c", "susp2_c"]
range = [500.0, 4000.0]
start = 2000.0
[[objectives]]
metric = "absorbed_power_w"
course = "belgian-pave"
speed_kmh = 20.0
t_end = 2.0
[[constraints]]
metric = "seat_peak_g"
course = "triangle-bump"
speed_kmh = 10.0
max = 2.5
[[constraints]]
metric = "frequency_hz"
mode = 1
min = "baseline"
[method]
max_evaluations = 4
"""
PROBLEM_TREE = tomllib_tree(PROBLEM)
PROBLEM_PATHS = [p for p, _ in paths(PROBLEM_TREE) if p]


def modes_of(path):
    """What `ridsim modes` does with a file: load, build on the VM, settle, linearise; accepted
    means a sane answer."""
    from ridsim_sym import pipeline
    case = pipeline.prepare(str(path), "flat", compile_c=False)
    try:
        _, modes = pipeline.modes(case)
    except SolveError:              # a vehicle the static solution cannot settle: said clearly
        return
    assert np.all(np.isfinite(modes.f_hz)) and np.all(modes.f_hz >= 0)


@pytest.mark.parametrize("sample", SAMPLES)
def test_mutated_vehicle_files_are_refused_or_sane(tmp_path_factory, sample):
    @given(st.lists(st.tuples(st.sampled_from(VEHICLE_PATHS), mutation), min_size=1,
                    max_size=3))
    def attempt(edits):
        tree = edited(VEHICLE, edits)
        path = tmp_path_factory.mktemp("vehicle") / "vehicle.toml"
        path.write_text(toml(tree))
        classify("vehicle file", lambda: modes_of(path))
    run_sample(sample, attempt)


@pytest.mark.parametrize("sample", SAMPLES)
def test_byte_damaged_vehicle_files_are_refused_or_sane(tmp_path_factory, sample):
    @given(st.binary(max_size=8), st.integers(0, len(SMALL.encode())), st.integers(0, 8))
    def attempt(insert, at, cut):
        data = SMALL.encode()
        path = tmp_path_factory.mktemp("bytes") / "vehicle.toml"
        path.write_bytes(data[:at] + insert + data[at + cut:])
        classify("damaged bytes", lambda: modes_of(path))
    run_sample(sample, attempt)


profiles = st.lists(st.tuples(st.floats(0.001, 5.0), st.floats(-1.0, 1.0)), min_size=1,
                    max_size=30).map(lambda steps: [[repr(float(x)), repr(y)] for x, y in zip(
                        np.cumsum([dx for dx, _ in steps]), (y for _, y in steps))])
garbage = st.lists(st.lists(st.one_of(numbers.map(repr), st.text(max_size=6)), min_size=0,
                            max_size=3), max_size=30)


@pytest.mark.parametrize("sample", SAMPLES)
def test_course_csvs_are_refused_or_built_into_a_model(tmp_path_factory, small_file, sample):
    """A course CSV through the real prepare on the VM (its function names, the relief check,
    the terrain table), not only through the reader."""
    @given(st.one_of(profiles, garbage,
                     st.tuples(profiles, garbage).map(lambda p: p[0] + p[1])),
           st.sampled_from(["course.csv", "run__1.csv", "a-.csv", "my  course.csv", "_x.csv"]))
    def attempt(rows, name):
        path = tmp_path_factory.mktemp("course") / name
        with open(path, "w", newline="") as handle:
            csv.writer(handle).writerows(rows)
        classify("course csv", lambda: prepared(small_file, str(path)))
    run_sample(sample, attempt)


course_names = st.one_of(
    st.sampled_from(["flat", "sine", "half-round-6in", "half-round-8in", "triangle-bump",
                     "lete48", "belgian-pave"]),
    st.builds(lambda h, unit: f"half-round:{h}{unit}",
              st.one_of(numbers.map(repr), st.text(max_size=5)),
              st.sampled_from(["", "in", "m", "mm", "ft", "cm", "x"])),
    st.builds(lambda rms, parts: "random:" + rms + "".join(":" + p for p in parts),
              st.one_of(numbers.map(repr), st.sampled_from(["1in", "0.5", "2.5cm"]),
                        st.text(max_size=4)),
              st.lists(st.one_of(st.integers(-3, 10**6).map(str),
                                 st.sampled_from(["waviness=", "corner=", "length="]).flatmap(
                                     lambda key: numbers.map(lambda v: key + repr(v))),
                                 st.text(max_size=6)), max_size=3)),
    st.text(max_size=20))


@pytest.mark.parametrize("sample", SAMPLES)
def test_course_names_and_seeds_are_refused_or_built_into_a_model(small_file, sample):
    @given(course_names, st.one_of(st.none(), st.integers(-3, 2**70)))
    def attempt(name, seed):
        classify("course name", lambda: prepared(small_file, name, seed=seed))
    run_sample(sample, attempt)


@pytest.mark.parametrize("sample", SAMPLES)
def test_seeds_speeds_and_courses_on_the_command_line_reach_an_answer(small_file, capsys,
                                                                       sample):
    """`spectral` does its whole work in milliseconds: the course, seed and speed as typed run
    through the parser, prepare, the static solution and the linear model."""
    @given(st.sampled_from(["lete48", "belgian-pave", "random:1in", "flat", "half-round-6in",
                            "random:0.5in:3"]),
           st.one_of(st.integers(-3, 2**70).map(str), st.text(max_size=4),
                     numbers.map(repr)),
           st.one_of(numbers.map(repr), st.sampled_from(["13.5", "0", "181", "-5"])))
    def attempt(course, seed, speed):
        capsys.readouterr()
        argv = ["spectral", str(small_file), "--course", course, "--seed", seed, "--speed",
                speed, "-q"]
        with bounded():
            code = main(argv)
        err = capsys.readouterr().err
        assert "internal error" not in err and "Traceback" not in err, (argv, err)
        assert code == 0 or (code == 2 and len(err.strip().splitlines()) == 1), (argv, err)
        OUTCOMES[f"seed and course: {'accepted' if code == 0 else 'refused'}"] += 1
    run_sample(sample, attempt)


@pytest.mark.parametrize("sample", SAMPLES)
def test_mutated_study_files_are_refused_or_run(tmp_path_factory, sample):
    """A study that loads and is small (a few seconds simulated) also runs, in process."""
    from ridsim_sym.study import load_study, run_study
    from test_nrmm import InProcess

    @given(st.lists(st.tuples(st.sampled_from(STUDY_PATHS), mutation), min_size=1, max_size=3))
    def attempt(edits):
        tree = edited(STUDY_TREE, edits)
        folder = tmp_path_factory.mktemp("study")
        (folder / "small.toml").write_text(SMALL)
        path = folder / "study.toml"
        path.write_text(toml(tree))

        def load_and_run():
            study = load_study(path)
            cases = study.cases()
            assert 0 < len(cases) <= 10_000
            if len(cases) <= 6 and sum(c["t_end"] for c in cases) <= 6.0:
                summary = run_study(study, folder / "s.h5", InProcess(), 1)
                assert summary["ok"] + summary["failed"] == len(cases)
        classify("study file", load_and_run)
    run_sample(sample, attempt)


@pytest.mark.parametrize("sample", SAMPLES)
def test_mutated_problem_files_are_refused_or_sane(tmp_path_factory, sample):
    """A design problem (`ridsim optimize`) that loads names an algorithm, and its designs in
    the bounds give every parameter a finite value in its range."""
    from ridsim_sym.optimize import _design, design_overrides, load_problem, _nominal

    @given(st.lists(st.tuples(st.sampled_from(PROBLEM_PATHS), mutation), min_size=1,
                    max_size=3))
    def attempt(edits):
        tree = edited(PROBLEM_TREE, edits)
        folder = tmp_path_factory.mktemp("problem")
        (folder / "small.toml").write_text(SMALL)
        path = folder / "problem.toml"
        path.write_text(toml(tree))

        def load():
            problem = load_problem(path)
            assert problem.algorithm()[0] in ("slsqp", "cobyqa", "nelder-mead", "nsga2")
            for model in problem.models:
                _, _, parameters = _nominal(problem, model)
                for u in (0.0, 0.5, 1.0):
                    x = _design(problem, [u] * len(problem.variables))
                    for name, value in design_overrides(problem, model, x).items():
                        parameters[name].check(value)
        classify("problem file", load)
    run_sample(sample, attempt)


@pytest.fixture(scope="module")
def archives(tmp_path_factory):
    """A real run archive and a real study archive, to damage."""
    from ridsim_sym.study import load_study, run_study
    from test_nrmm import InProcess
    from test_study import study_file
    folder = tmp_path_factory.mktemp("archives")
    study = load_study(study_file(folder, STUDY.replace("[10.0, 20.0]", "[10.0]").replace(
        "{ scale = [0.8, 1.0, 1.2] }", "{ scale = [1.0] }")))
    run_study(study, folder / "study.h5", InProcess(), 1)
    assert main(["simulate", str(folder / "small.toml"), "--course", "triangle-bump",
                 "--speed", "20", "--t-end", "1", "--out", str(folder / "runs.h5"), "-q"]) == 0
    return {name: (folder / f"{name}.h5").read_bytes() for name in ("study", "runs")}


@pytest.mark.parametrize("sample", SAMPLES)
def test_damaged_archives_are_refused_or_read(tmp_path_factory, archives, sample):
    """An archive is untrusted input: bytes overwritten anywhere in a real one, then read as
    report, export and a resumed job read it."""
    from ridsim_sym.io import list_runs, read_result
    from ridsim_sym.io.archive import read_study

    @given(st.sampled_from(sorted(archives)), st.floats(0.0, 1.0), st.binary(min_size=1,
                                                                             max_size=64))
    def attempt(name, where, noise):
        data = bytearray(archives[name])
        at = int(where * (len(data) - 1))
        data[at:at + len(noise)] = noise
        path = tmp_path_factory.mktemp("damaged") / f"{name}.h5"
        path.write_bytes(bytes(data[:len(archives[name])]))

        def read():
            if name == "study":
                read_study(path)
            for run_id in list_runs(path):
                read_result(path, run_id).columns()
        classify("archive", read)
    run_sample(sample, attempt)


OPTIONS = {"--model": st.sampled_from(["I", "II", "III", "IV", "", "x" * 50]),
           "--course": st.sampled_from(["flat", "moon", "sine", "", "/dev/null", "/",
                                        "half-round:3", "random:1in:2"]),
           "--speed": numbers.map(repr), "--t-end": numbers.map(repr),
           "--set": st.sampled_from(["m_h=1", "m_h=-1", "m_h=nan", "x=1", "=", "m_h"]),
           "--out": st.sampled_from(["", "/", "a.txt", "x/", "x.fmu"]),
           "--plot": st.sampled_from(["a.xyz", "", "/"]), "--rtol": numbers.map(repr),
           "--seed": st.integers(-5, 5).map(str), "--bracket": st.just("5 1"),
           "--workers": st.integers(-2, 3).map(str), "--wheel": st.text(max_size=5),
           "--stiffness": st.sampled_from(["secant", "tangent", "soft"])}


@pytest.mark.parametrize("sample", SAMPLES)
def test_command_lines_are_refused_or_reach_the_work(monkeypatch, capsys, small_file, sample):
    """The command line's checks and the real prepare (on the VM): a command that passes them
    reaches the first long piece of work (stubbed here: it stands for minutes of computing),
    one that does not gets one line and exit 2."""
    from ridsim_sym import fmi, pipeline, sensitivities, speeds, study, validate

    class Reached(BaseException):          # past the CLI's guard for bugs
        pass

    def work(*args, **kwargs):
        raise Reached
    for module, name in ((pipeline, "run"), (speeds, "limiting_speed"),
                         (speeds, "limiting_speeds"), (study, "run_study"), (validate, "run"),
                         (sensitivities, "metric_sensitivities"), (fmi, "export_fmu")):
        monkeypatch.setattr(module, name, work)
    monkeypatch.setenv("RIDSIM_COMPILE", "0")

    @given(st.sampled_from(["simulate", "modes", "limits", "sweep", "report", "courses",
                            "validate", "sensitivities", "fmu", "frobnicate"]),
           st.sampled_from([str(small_file), "nope", "", "/dev/zero"]),
           st.lists(st.sampled_from(sorted(OPTIONS)).flatmap(
               lambda o: OPTIONS[o].map(lambda v: [o, *v.split(" ")])), max_size=4))
    def attempt(command, target, options):
        capsys.readouterr()                    # what an earlier input printed is not this one's
        argv = [command, target, *[part for option in options for part in option]]
        with bounded():
            try:
                code = main(argv)
            except Reached:
                OUTCOMES["command line: reached the work"] += 1
                return
            except SystemExit as exit:                  # argparse's --help
                code = exit.code
        err = capsys.readouterr().err
        assert "internal error" not in err and "Traceback" not in err, (argv, err)
        if code == 0:
            OUTCOMES["command line: accepted"] += 1
            return
        assert code == 2 and len(err.strip().splitlines()) == 1, (argv, code, err)
        OUTCOMES["command line: refused"] += 1
    run_sample(sample, attempt)
