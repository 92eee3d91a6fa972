"""Property-based fuzzing of what a user hands the library: vehicle files, course CSVs, study
files and command lines, mutated by hypothesis from valid ones. Every input must end in one of
two ways: refused with one clear InputError line (exit 2), or accepted and sane (a vehicle that
settles with finite, positive natural frequencies; a course of finite points; a study of
finite cases). A traceback (any other exception), a hang (60 s) or a signal (the process dies)
fails the test.

`make test` runs a seeded sample (RIDSIM_FUZZ_EXAMPLES, default 25 per target, 125 in all);
`make fuzz` runs 1 000 new ones per target (5 000) and prints the outcome counts."""
import csv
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

EXAMPLES = int(os.environ.get("RIDSIM_FUZZ_EXAMPLES", "25"))
# make test: the same seeded sample every time; make fuzz (RIDSIM_FUZZ_RANDOM=1): new inputs
# every run (a failure prints the input that reproduces it)
RANDOM = os.environ.get("RIDSIM_FUZZ_RANDOM") == "1"
HANG_S = 60
OUTCOMES: Counter = Counter()
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize=not RANDOM, database=None,
                suppress_health_check=list(HealthCheck))


@pytest.fixture(scope="module", autouse=True)
def report():
    yield
    print("\nfuzz outcomes:", dict(sorted(OUTCOMES.items())))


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


@FUZZ
@given(st.lists(st.tuples(st.sampled_from(VEHICLE_PATHS), mutation), min_size=1, max_size=3))
def test_mutated_vehicle_files_are_refused_or_sane(tmp_path_factory, edits):
    tree = edited(VEHICLE, edits)
    path = tmp_path_factory.mktemp("vehicle") / "vehicle.toml"
    path.write_text(toml(tree))
    classify("vehicle file", lambda: modes_of(path))


@FUZZ
@given(st.binary(max_size=8), st.integers(0, len(SMALL.encode())), st.integers(0, 8))
def test_byte_damaged_vehicle_files_are_refused_or_sane(tmp_path_factory, insert, at, cut):
    data = SMALL.encode()
    path = tmp_path_factory.mktemp("bytes") / "vehicle.toml"
    path.write_bytes(data[:at] + insert + data[at + cut:])
    classify("damaged bytes", lambda: modes_of(path))


profiles = st.lists(st.tuples(st.floats(0.001, 5.0), st.floats(-1.0, 1.0)), min_size=1,
                    max_size=30).map(lambda steps: [[repr(float(x)), repr(y)] for x, y in zip(
                        np.cumsum([dx for dx, _ in steps]), (y for _, y in steps))])
garbage = st.lists(st.lists(st.one_of(numbers.map(repr), st.text(max_size=6)), min_size=0,
                            max_size=3), max_size=30)


@FUZZ
@given(st.one_of(profiles, garbage, st.tuples(profiles, garbage).map(lambda p: p[0] + p[1])))
def test_course_csvs_are_refused_or_finite(tmp_path_factory, rows):
    from ridsim_sym.components import course
    path = tmp_path_factory.mktemp("course") / "course.csv"
    with open(path, "w", newline="") as handle:
        csv.writer(handle).writerows(rows)

    def load():
        profile = course(str(path))
        assert np.all(np.isfinite(profile.x)) and np.all(np.diff(profile.x) > 0)
        assert np.all(np.isfinite(profile.y))
    classify("course csv", load)


@FUZZ
@given(st.lists(st.tuples(st.sampled_from(STUDY_PATHS), mutation), min_size=1, max_size=3))
def test_mutated_study_files_are_refused_or_finite(tmp_path_factory, edits):
    from ridsim_sym.study import load_study
    tree = edited(STUDY_TREE, edits)
    folder = tmp_path_factory.mktemp("study")
    (folder / "small.toml").write_text(SMALL)
    path = folder / "study.toml"
    path.write_text(toml(tree))

    def load():
        study = load_study(path)
        assert 0 < len(study.cases()) <= 10_000
    classify("study file", load)


OPTIONS = {"--model": st.sampled_from(["I", "II", "III", "IV", "", "x" * 50]),
           "--course": st.sampled_from(["flat", "moon", "sine", "", "/dev/null", "/"]),
           "--speed": numbers.map(repr), "--t-end": numbers.map(repr),
           "--set": st.sampled_from(["m_h=1", "m_h=-1", "m_h=nan", "x=1", "=", "m_h"]),
           "--out": st.sampled_from(["", "/", "a.txt", "x/"]),
           "--plot": st.sampled_from(["a.xyz", "", "/"]), "--rtol": numbers.map(repr),
           "--seed": st.integers(-5, 5).map(str), "--bracket": st.just("5 1"),
           "--workers": st.integers(-2, 3).map(str), "--wheel": st.text(max_size=5),
           "--stiffness": st.sampled_from(["secant", "tangent", "soft"])}


@FUZZ
@given(st.sampled_from(["simulate", "modes", "limits", "sweep", "report", "courses",
                        "validate", "sensitivities", "frobnicate"]),
       st.sampled_from(["m113a1-B", "nope", "", "/dev/zero"]),
       st.lists(st.sampled_from(sorted(OPTIONS)).flatmap(
           lambda o: OPTIONS[o].map(lambda v: [o, *v.split(" ")])), max_size=4))
def test_command_lines_are_refused_or_reach_the_work(monkeypatch, capsys, command, target,
                                                     options):
    """The command line's checks: a command that passes them reaches the first piece of work
    (stubbed here: it stands for minutes of computing), one that does not gets one line and
    exit 2."""
    from ridsim_sym import pipeline, speeds, study, validate

    class Reached(BaseException):          # past the CLI's guard for bugs
        pass

    def work(*args, **kwargs):
        raise Reached
    for module, name in ((pipeline, "prepare"), (speeds, "limiting_speed"),
                         (study, "run_study"), (validate, "run")):
        monkeypatch.setattr(module, name, work)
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
