"""Tables 4.4 and 4.9: config B's MODEL II natural frequencies (secant stiffness) by wheel model
and by track model, against the thesis, on CasADi's VM (modes only)."""
import numpy as np
import pytest

from ridsim_sym.validate import model_ii_rows


@pytest.fixture(scope="module")
def rows():
    return model_ii_rows()


def test_model_ii_frequencies_by_wheel_model_are_table_4_4s(rows):
    table = [r for r in rows if "Table 4.4" in r["quantity"]]
    assert len(table) == 5 * 7
    worst = max(abs(r["error_pct"]) for r in table)
    assert worst < 3.0, worst


def test_model_ii_frequencies_by_track_model_are_table_4_9s(rows):
    """Every track model within 3 %, track 4 (discrete springs between the road wheels, Table
    4.8) included: its springs stay out of the secant matrix as every track load does, for eq
    2.80 holds suspension and wheel springs only and the track enters eq 2.85's applied forces,
    so a track model moves the frequencies only through the static state it settles to. With
    the springs in the matrix the rear wheel modes were 6-16 % high (the coupled chain spread
    them over 11.8-13.9 Hz where the thesis has 11.92-11.97)."""
    table = [r for r in rows if "Table 4.9" in r["quantity"]]
    assert len(table) == 4 * 7
    bounce_4 = next(r for r in table if "track 4, bounce" in r["quantity"])
    worst = max((r for r in table if r is not bounce_4), key=lambda r: abs(r["error_pct"]))
    assert abs(worst["error_pct"]) < 3.0, worst["quantity"]
    assert 3.0 < bounce_4["error_pct"] < 3.5


def test_track_4s_bounce_is_explained_by_the_a1_springs_secant():
    """Table 4.9's one row beyond 3 %: track 4's bounce, 1.882 Hz against 1.820 (+3.4 %). Track 4
    (VEHDYN II's springs, eqs I.26-I.30) loads no road wheel at rest on flat ground, so the
    stations settle 0.055 m deep instead of track 2's 0.064-0.076 m, and Fig 3.15's spring (the
    torsion bar on its arm: stiff near zero force, soft in jounce) has a higher secant there,
    130 against 123-127 kN/m. The thesis has track 4's bounce 1.9 % below track 1's, ours is 1.4 %
    above; a linear A1 spring (to 35ef85e) put it 3.9 % below. Held here: the stations' depth and
    secant as the explanation says."""
    from ridsim_sym import pipeline
    depth, secant = {}, {}
    for track in ("2", "4"):
        case = pipeline.prepare("m113a1-B", "flat", model="II", track=track, compile_c=False)
        settled = pipeline.equilibrium(case)
        zeros = np.zeros(case.model.n)
        values = np.array(case.model.functions["outputs"](0.0, settled.q, zeros, zeros, case.p))
        names = case.model.output_names
        d = np.array([values[names.index(f"susp{i}_deflection")] for i in range(1, 6)]).ravel()
        force = np.array([values[names.index(f"susp{i}_force")] for i in range(1, 6)]).ravel()
        depth[track], secant[track] = d, force / d
    assert np.all(depth["4"] < 0.057) and np.all(depth["2"] > 0.063)
    assert secant["4"].min() > secant["2"].max() + 2000.0
