"""Tables 4.4 and 4.9: config B's MODEL II natural frequencies (secant stiffness) by wheel model
and by track model, against the thesis, on CasADi's VM (modes only)."""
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
    worst = max(table, key=lambda r: abs(r["error_pct"]))
    assert abs(worst["error_pct"]) < 3.0, worst["quantity"]
