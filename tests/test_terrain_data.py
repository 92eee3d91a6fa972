"""The terrain as run-time data (components/terrain.py, terrain_pieces.c): one compiled model
per vehicle variant serves every course. The run-time surface is the profile's own, to the
last bit, with its derivatives; a second course builds nothing; models on different courses
used in turn each read their own; the table's size does not change an answer; a kernel with no
course installed fails rather than reads nothing."""
import json
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from ridsim_sym import pipeline
from ridsim_sym.cli import main
from ridsim_sym.components import course
from ridsim_sym.components.terrain import (CURVATURE_SLIVER, EXTENT, Profile, _surface_function,
                                           run_time_surface, run_time_top)
from ridsim_sym.core.compile import compile_count

needs_run_time_terrain = pytest.mark.skipif(run_time_surface() is None, reason="no C compiler")
TWO_AXLE = str(Path(__file__).resolve().parents[1] / "examples" / "two-axle.toml")
METRICS = ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2", "absorbed_power_w")


def edge_points(profile):
    """Points at and around every vertex, the fillets' ends, the extents and beyond them."""
    starts = profile.pieces()[0]
    rng = np.random.default_rng(5)
    return np.concatenate([profile.x, starts, np.nextafter(starts, -np.inf),
                           [-2 * EXTENT, -EXTENT, EXTENT, 2 * EXTENT, profile.x[-1] + 1e-12],
                           rng.uniform(profile.x[0] - 2, profile.x[-1] + 2, 500)])


@needs_run_time_terrain
@pytest.mark.parametrize("profile", [course("half-round-6in"), course("lete48"), course("flat"),
                                     Profile("one-step", [0.0, 1.0], [0.0, 0.3], 1.0)],
                         ids=lambda p: p.name)
def test_the_run_time_surface_is_the_profiles_own_with_its_derivatives(profile):
    """What the kernels read from the table equals the profile's pieces bit for bit (numpy,
    the same formulas), and the VM's look-up (the graph with the profile in it) to rounding;
    CasADi's first and second derivatives of it are the slope and the curvature."""
    x = edge_points(profile)
    profile.install()
    surface = run_time_surface()
    ours = np.array([[float(v) for v in surface(point)] for point in x]).T
    np.testing.assert_array_equal(ours, np.array(profile.surface(x)))
    vm = np.array(_surface_function(profile)(ca.DM(x[None, :]))).reshape(3, -1)
    np.testing.assert_allclose(ours[0], vm[0], rtol=1e-12, atol=1e-12)
    # the look-up's slope is exact but in the slivers before each piece, where it follows the
    # curvature across the sliver
    np.testing.assert_allclose(ours[1], vm[1], rtol=1e-12,
                               atol=1e-12 + CURVATURE_SLIVER * np.abs(ours[2]).max())
    assert float(run_time_top()(0.0)) == np.max(profile.y)
    point = ca.SX.sym("x")
    h, s, k = surface(point)
    derivatives = ca.Function("d", [point], [ca.jacobian(h, point), ca.hessian(h, point)[0],
                                             ca.jacobian(s, point)])
    for value, slope, curvature in zip(x[::7], ours[1, ::7], ours[2, ::7]):
        dh, d2h, ds = (float(v) for v in derivatives(value))
        assert (dh, d2h, ds) == (slope, curvature, curvature)


@needs_run_time_terrain
def test_a_kernel_with_no_course_installed_fails_rather_than_reads_nothing():
    script = ("from ridsim_sym.components.terrain import run_time_surface\n"
              "try:\n    run_time_surface()(0.5)\nexcept RuntimeError as error:\n"
              "    print('failed' if 'Evaluation failed' in str(error) else error)\n")
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout.strip() == "failed", run.stderr[-500:]


def crossing(case, t_end=1.5):
    return pipeline.run(case, t_end)[3]


@needs_run_time_terrain
def test_cases_on_different_courses_used_in_turn_each_read_their_own(tmp_path):
    """One variant, one library: cases prepared on two courses, run in turn (and a third
    prepared between), give each course's answer every time, and the two answers differ."""
    bump = pipeline.prepare(TWO_AXLE, "triangle-bump", wheel="adaptive-spring", speed_kmh=15.0)
    first = crossing(bump)
    builds = compile_count()
    round_ = pipeline.prepare(TWO_AXLE, "half-round-8in", wheel="adaptive-spring",
                              speed_kmh=15.0)
    assert round_.model.functions["ode"] is bump.model.functions["ode"]       # the same library
    other = crossing(round_)
    pipeline.prepare(TWO_AXLE, "sine", wheel="adaptive-spring", speed_kmh=15.0)
    again = crossing(bump)
    assert compile_count() == builds
    assert all(again[k] == first[k] for k in METRICS), (first, again)
    assert all(abs(other[k] - first[k]) > 1e-3 * abs(first[k]) for k in METRICS[:3])


@needs_run_time_terrain
def test_a_100000_point_csv_runs_and_gives_what_its_first_stretch_gives(tmp_path):
    """The table's size does not change an answer (a binary search): a 100 000-point course
    whose first 10 m are a short course's 1 281 points, level after, gives the short course's
    metrics over the first 10 m, to the last bit. (A spacing of 1/128 m, exact in binary: the
    two files' median spacings, hence the integrators' step bounds, are equal.)"""
    x = np.arange(100_000) / 128.0
    bumps = np.where(x <= 10.0, 0.04 * np.sin(np.pi * x / 0.8) ** 2 * (x > 2.0), 0.0)
    short, long_ = tmp_path / "short.csv", tmp_path / "long.csv"
    for path, n in ((short, 1281), (long_, x.size)):
        path.write_text("x,y\n" + "\n".join(f"{a!r},{b!r}" for a, b in
                                            zip(x[:n].tolist(), bumps[:n].tolist())))
    results = [crossing(pipeline.prepare(TWO_AXLE, str(path), wheel="adaptive-spring",
                                         speed_kmh=18.0), t_end=2.0) for path in (short, long_)]
    assert results[0]["seat_peak_g"] > 0.05                        # the bumps are felt
    assert all(results[0][k] == results[1][k] for k in METRICS)


@needs_run_time_terrain
def test_after_the_first_course_the_next_courses_start_with_no_compile(capsys, tmp_path):
    """The issue's check through the CLI: after m113a1-B on the 6" half-round, the 8", LETE48
    and a CSV course build nothing (the builds are counted)."""
    csv = tmp_path / "my.csv"
    csv.write_text("x,y\n0,0\n1,0.05\n2,0\n3,0.08\n4,0\n")
    argv = ["simulate", "m113a1-B", "--t-end", "0.3", "--speed", "10", "--json",
            "--out", str(tmp_path / "runs.h5")]
    assert main([*argv, "--course", "half-round-6in"]) == 0
    builds = compile_count()
    for name in ("half-round-8in", "lete48", str(csv)):
        assert main([*argv, "--course", name]) == 0
    assert compile_count() == builds
    lines = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [line["course"] for line in lines[1:]] == ["half-round-8in", "lete48", "my"]
    assert all(line["build"]["cached"] and line["build"]["compile_s"] == 0 for line in lines[1:])
    assert len({line["build"]["library"] for line in lines}) == 1


def test_random_amplitudes_make_the_rms_the_ensembles_not_each_samples():
    """amplitudes=rayleigh: each line's amplitude Rayleigh-distributed (a Gaussian profile's),
    so samples differ in rms and their mean square is the target's; fixed amplitudes (the
    default, what the bands use) give every sample exactly the target."""
    import numpy as np

    from ridsim_sym.components.terrain import rms_roughness
    from ridsim_sym.errors import InputError
    fixed = [rms_roughness(course(f"random:1in:{s}:length=100m").y) for s in range(5)]
    np.testing.assert_allclose(fixed, 0.0254, rtol=1e-12)
    rayleigh = np.array([rms_roughness(course(f"random:1in:{s}:length=100m:amplitudes=rayleigh")
                                       .y) for s in range(100)])
    assert rayleigh.std() / rayleigh.mean() > 0.02                 # the samples differ
    assert np.mean(rayleigh ** 2) == pytest.approx(0.0254 ** 2, rel=0.05)
    assert "Rayleigh amplitudes" in course("random:1in:3:amplitudes=rayleigh").description
    with pytest.raises(InputError, match="amplitudes=fixed|rayleigh"):
        course("random:1in:amplitudes=gaussian")
