"""`ridsim optimize`: a known optimum recovered against a fine scan, the gradient against finite
differences, a killed job resumed without repeating what it recorded, bad problem files in one
line, the overlay that gives the optimum's runs, the front of two objectives."""
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from models import example_files
from ridsim_sym import pipeline
from ridsim_sym.cli import main
from ridsim_sym.optimize import (GRADIENT_RTOL, Evaluations, central_gradient, load_problem,
                                 optimize, write_outputs)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TWO_AXLE = EXAMPLES / "two-axle.toml"


class Inline:
    """The executor interface, in this process: the tests count what it runs."""

    name = "inline"

    def __init__(self, stop_after=None):
        self.ran, self.stop_after = 0, stop_after

    @contextmanager
    def kept_open(self):
        yield self

    def map_unordered(self, function, jobs):
        from ridsim_sym.optimize import run_task
        for index, job in enumerate(jobs):
            if self.stop_after is not None and self.ran >= self.stop_after:
                raise KeyboardInterrupt               # the job is killed here
            self.ran += 1
            yield index, run_task(job)


def problem_file(folder, body, name="p"):
    path = Path(folder) / f"{name}.toml"
    path.write_text(f'name = "{name}"\nvehicle = "{TWO_AXLE}"\n' + body)
    return path


DAMPING_1D = """
[[variables]]
name = "damping"
parameters = "susp?_c"
scale = [0.2, 1.0]
start = 0.9

[[objectives]]
metric = "absorbed_power_w"
course = "belgian-pave"
speed_kmh = 30.0
t_end = 10.0
"""


def absorbed_power(damping, rtol=GRADIENT_RTOL):
    case = pipeline.prepare(str(TWO_AXLE), "belgian-pave", speed_kmh=30.0,
                            overrides={"susp1_c": 2000.0 * damping, "susp2_c": 2000.0 * damping})
    return pipeline.run(case, 10.0, rtol=rtol)[3]["absorbed_power_w"]


def test_the_optimum_damping_is_the_fine_scan_s(tmp_path):
    """The two-axle example's damping (both axles, a factor on 2 kN s/m) that minimises the
    driver's absorbed power on the pave at 30 km/h: interior (0.2 and 1.0 are both worse),
    found by SLSQP (the metric is smooth) within 0.02 of a 0.01-step scan's best."""
    problem = load_problem(problem_file(tmp_path, DAMPING_1D))
    assert problem.algorithm()[0] == "slsqp"
    report = optimize(problem, tmp_path / "o.h5", Inline())
    found = report["optimum"]["x"]["damping"]
    scan = np.arange(0.30, 0.51, 0.01)
    values = [absorbed_power(d) for d in scan]
    best = scan[int(np.argmin(values))]
    assert 0.3 < best < 0.5 and absorbed_power(0.2) > min(values) < absorbed_power(1.0)
    assert abs(found - best) <= 0.02
    key = "absorbed_power_w[belgian-pave@30kmh]"
    assert report["optimum"]["values"][key] == pytest.approx(min(values), rel=0.005)
    assert report["optimum"]["values"][key] < report["baseline"]["values"][key]


def test_the_gradient_is_the_finite_difference_of_the_metric(tmp_path):
    """SLSQP's gradient (central differences on the unit scale, step 0.02, runs at
    GRADIENT_RTOL) against central differences of the metric itself at a tenth of the step, on
    the smooth absorbed power; at the ride tolerance the differences scatter far more."""
    problem = load_problem(problem_file(tmp_path, DAMPING_1D))
    evaluations = Evaluations(problem, tmp_path / "g.h5", Inline())
    key = problem.objectives[0].key
    f = lambda u: evaluations.evaluate(None, [np.array([0.2 + 0.8 * u[0]])])[0][key]
    u = np.array([0.6])
    gradient, _ = central_gradient(problem, None, evaluations, u, 0.02, f)
    fine = (absorbed_power(0.2 + 0.8 * 0.602) - absorbed_power(0.2 + 0.8 * 0.598)) / 0.004
    assert gradient[0] == pytest.approx(fine, rel=0.01)
    assert abs(gradient[0]) > 0.1          # the metric moves with the damping here
    # why the runs are tightened: at the ride tolerance the differences over steps
    # 0.0025-0.04 scatter by 15 % (measured; 0.2 % at GRADIENT_RTOL)
    loose = [(absorbed_power(0.2 + 0.8 * (0.6 + h), 1e-3)
              - absorbed_power(0.2 + 0.8 * (0.6 - h), 1e-3)) / (2 * h)
             for h in (0.0025, 0.005, 0.01, 0.02, 0.04)]
    assert max(loose) / min(loose) - 1 > 0.05


TWO_VARIABLES = """
[[variables]]
name = "rate"
parameters = "susp?_k"
scale = [0.4, 2.5]

[[variables]]
name = "damping"
parameters = "susp?_c"
scale = [0.2, 4.0]

[[objectives]]
metric = "absorbed_power_w"
course = "belgian-pave"
speed_kmh = 30.0
t_end = 10.0

[[constraints]]
metric = "seat_peak_g"
course = "triangle-bump"
speed_kmh = 20.0
max = 2.5

[method]
max_evaluations = 16
"""


def test_a_killed_optimisation_resumes_without_repeating_what_it_recorded(tmp_path):
    problem = load_problem(problem_file(tmp_path, TWO_VARIABLES))
    assert problem.algorithm()[0] == "cobyqa"            # a peak constraint: not smooth
    whole = optimize(problem, tmp_path / "whole.h5", Inline())
    killed = Inline(stop_after=9)
    with pytest.raises(KeyboardInterrupt):
        optimize(problem, tmp_path / "killed.h5", killed)
    resumed = Inline()
    report = optimize(load_problem(problem.source), tmp_path / "killed.h5", resumed)
    assert report["kept"] == 8 and report["ran"] == resumed.ran    # the batch under way: lost
    assert report["kept"] + report["ran"] == whole["evaluations"] == report["evaluations"]
    assert report["optimum"] == whole["optimum"]
    again = Inline()
    assert optimize(problem, tmp_path / "killed.h5", again)["ran"] == 0 and again.ran == 0
    best = report["optimum"]
    assert best["feasible"] and best["constraints"][0]["active"] == ["max"]


def test_the_overlay_gives_the_optimum_and_names_its_problem(tmp_path):
    problem = load_problem(problem_file(tmp_path, TWO_VARIABLES))
    out = tmp_path / "o.h5"
    report = optimize(problem, out, Inline())
    paths = write_outputs(problem, report, out)
    text = Path(paths["overlay"]).read_text()
    assert "[design.scales]" in text and problem.source_sha256 in text
    case = pipeline.prepare(paths["overlay"], "belgian-pave", speed_kmh=30.0)
    value = pipeline.run(case, 10.0)[3]["absorbed_power_w"]
    assert value == pytest.approx(report["optimum"]["values"][
        "absorbed_power_w[belgian-pave@30kmh]"], rel=1e-9)
    rows = Path(paths["csv"]).read_text().splitlines()
    assert len(rows) == 1 + len(report["models"][0]["history"]) and rows[0].startswith("model,")
    with pytest.raises(Exception, match="--force"):
        write_outputs(problem, report, out)                   # never replaced quietly


def test_two_objectives_give_a_front_no_design_of_which_another_beats(tmp_path):
    problem = load_problem(problem_file(tmp_path, """
[[variables]]
name = "damping"
parameters = "susp?_c"
scale = [0.2, 4.0]

[[objectives]]
metric = "absorbed_power_w"
course = "belgian-pave"
speed_kmh = 30.0
t_end = 10.0

[[objectives]]
metric = "seat_peak_g"
course = "triangle-bump"
speed_kmh = 20.0

[method]
population = 6
generations = 2
"""))
    assert problem.algorithm()[0] == "nsga2"
    report = optimize(problem, tmp_path / "f.h5", Inline())
    front = report["models"][0]["front"]
    keys = [g.key for g in problem.objectives]
    points = [(f["values"][keys[0]], f["values"][keys[1]]) for f in front]
    assert len(points) >= 2
    for a in points:
        assert not any(b[0] <= a[0] and b[1] <= a[1] and b != a for b in points)
    # the trade-off: less damping, less power and a higher peak over the bump
    assert points == sorted(points) and [p[1] for p in points] == sorted(
        [p[1] for p in points], reverse=True)


@pytest.mark.parametrize("body, fragment", [
    ('[[objectives]]\nmetric = "absorbed_power_w"\ncourse = "lete48"\nspeed_kmh = 12.0\n',
     "variables: missing"),
    (TWO_VARIABLES.replace('metric = "seat_peak_g"', 'metric = "seat_pek_g"'),
     "is not one of"),
    (TWO_VARIABLES.replace('parameters = "susp?_k"', 'parameters = "spring?_k"'),
     "unknown parameter"),
    (TWO_VARIABLES.replace("scale = [0.4, 2.5]", "scale = [2.5, 0.4]"), "low < high"),
    (TWO_VARIABLES.replace('course = "belgian-pave"', 'course = "belgian-pav"'),
     "unknown course"),
    (TWO_VARIABLES.replace("max = 2.5", ""), "needs min or max"),
    (TWO_VARIABLES.replace('speed_kmh = 20.0\n', ''), "needs speed_kmh"),
    (TWO_VARIABLES.replace("max_evaluations = 16", 'algorithm = "slsqp"'), "needs smooth"),
    (TWO_VARIABLES.replace("scale = [0.4, 2.5]", "scale = [0.4, 1e12]"), "outside"),
])
def test_bad_problem_files_get_one_line(capsys, tmp_path, body, fragment):
    path = problem_file(tmp_path, body)
    assert main(["optimize", str(path), "--out", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err, err


def test_the_problem_reference_is_generated():
    from ridsim_sym.optimize import EXAMPLE, json_schema, problem_markdown
    jsonschema = pytest.importorskip("jsonschema")
    import tomllib
    root = Path(__file__).resolve().parents[1]
    assert (root / "docs" / "problem_file.md").read_text().strip() == problem_markdown().strip()
    jsonschema.validate(tomllib.loads(EXAMPLE), json_schema())
    problems = example_files("problem")
    assert len(problems) >= 4
    for example in problems:
        jsonschema.validate(tomllib.loads(example.read_text()), json_schema())
        load_problem(example)


@pytest.mark.parametrize("table, fragment", [
    ('[design]\nsource = "x"\n', "sets nothing"),
    ('[design]\nsource = "x"\n[design.scales]\n"susp?_k" = -1.0\n', "must be positive"),
    ('[design]\nsource = "x"\n[design.values]\n"spring?_k" = 1.0\n', "unknown parameter"),
])
def test_a_damaged_design_overlay_is_one_line(capsys, tmp_path, table, fragment):
    overlay = tmp_path / "d.toml"
    overlay.write_text(f'extends = "{TWO_AXLE}"\n' + table)
    assert main(["modes", str(overlay)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and fragment in err, err


def test_the_example_through_the_command_on_dask_gives_the_inline_optimum(capsys, tmp_path):
    """examples/optimize-two-axle.toml end to end: `ridsim optimize --dask --json` (a local
    cluster kept for the job) finds what the in-process run finds, and writes the archive,
    the CSV, the figure and the overlay."""
    import json
    example = EXAMPLES / "optimize-two-axle.toml"
    inline = optimize(load_problem(example), tmp_path / "inline.h5", Inline())
    out = tmp_path / "dask.h5"
    assert main(["optimize", str(example), "--dask", "--workers", "2", "--out", str(out),
                 "--json", "-q"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["optimum"]["x"] == inline["optimum"]["x"]
    assert report["optimum"]["values"] == inline["optimum"]["values"]
    for key in ("archive", "csv", "figure", "overlay"):
        assert Path(report[key]).is_file(), key
    assert report["executor"].startswith("local Dask cluster")
