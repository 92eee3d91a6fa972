"""Vehicle files: a layout from a file alone, `extends`, and one clear line per mistake."""
import json

import pytest

from ridsim_sym.cli import main
from ridsim_sym.vehicles import bundled, vehicles
from ridsim_sym.vehicles.files import load

# A two-axle wheeled vehicle with rigid seat: vertical independent stations, point contact.
SMALL = """
name = "two-axle"
description = "two-axle test vehicle"
default_model = "I"

[hull]
mass = 1000.0
pitch_inertia = 900.0
cg_height = 0.8
front = 1.8
rear = -1.8
top = 0.6
bottom = -0.3

[seat]
type = "rigid"
a = 0.5
b = 0.3

[contact]
model = "point"
radius = 0.4

[models.I]
[[models.I.stations]]
type = "vertical"
a = 1.2
b = -0.2
wheel_mass = 60.0
law = { k = 40000.0, c = 2000.0 }
[[models.I.stations]]
type = "vertical"
a = -1.3
b = -0.2
wheel_mass = 60.0
law = { k = 40000.0, c = 2000.0, spring = { x = [-0.1, 0.0, 0.1], y = [-4000.0, 0.0, 4000.0], source = "test" } }

[[estimates]]
name = "pitch_inertia"
value = 900.0
unit = "kg m^2"
source = "made up for the test"
calibrated_against = "nothing"
"""


def write(tmp_path, text, name="vehicle.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_layout_defined_only_in_a_file_settles_at_its_measured_height(tmp_path, capsys):
    path = write(tmp_path, SMALL)
    assert main(["modes", str(path), "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)
    f = sorted(m["f_hz"] for m in modes["modes"])
    assert len(f) == 4
    # quarter-car check for the heave: k_total = 2 * (40 000 + 40 000 table) in series with the
    # 612 913 N/m tyres, sprung 1000 kg -> f just above 1.9 Hz; wheel hop near 17 Hz
    assert 1.5 < f[1] < 2.5 and 14 < f[-1] < 20


def test_extends_merges_tables_and_replaces_values(tmp_path):
    base = write(tmp_path, SMALL, "base.toml")
    child = write(tmp_path, 'extends = "base.toml"\nname = "heavier"\n[hull]\nmass = 1500.0\n')
    spec = load(child)
    assert spec["name"] == "heavier" and spec["hull"]["mass"] == 1500.0
    assert spec["hull"]["pitch_inertia"] == 900.0 and base.exists()


def test_bundled_vehicles_load_and_say_what_they_are():
    names = vehicles()
    assert {"m113a1-A", "m113a1-B", "m113a1-C", "m113a1-D"} <= set(names)
    assert {"sfav", "m923"} <= set(names)
    for name, path in bundled().items():
        spec = load(path)
        if name.startswith("m113a1"):
            assert {"I", "II", "III", "III-midpoint", "III-shocks-125", "III-shocks-all",
                    "III-hydrogas-all", "III-hydrogas-125",
                    "III-hydrogas-15"} == set(spec["models"])
            assert spec["models"]["III-midpoint"]["stations"] == spec["models"]["III"]["stations"]
            assert spec["default_model"] == "III"
        assert spec["estimates"] and all(e["source"] for e in spec["estimates"])
    assert load(bundled()["m113a1-C"])["track"]["pretension"] == 7500.0


MISTAKES = [
    ("[hull]\nmass = 1000.0", "[hull]\nmass = 1000.0\nmass = 2.0", "not valid TOML"),
    ("[hull]", "[hul]", "unknown key 'hul' (did you mean hull?)"),
    ("mass = 1000.0\n", "", "hull.mass: missing"),
    ("mass = 1000.0", "mass = -1000.0", "hull.mass: must be positive"),
    ("mass = 1000.0", 'mass = "heavy"', "hull.mass: must be a finite number"),
    ("mass = 1000.0", "mass = nan", "hull.mass: must be a finite number"),
    ("rear = -1.8", "rear = 1.8", "hull.rear: must be negative"),
    ('type = "vertical"\na = 1.2', 'type = "macpherson"\na = 1.2', "is not one of"),
    ("wheel_mass = 60.0\nlaw = { k = 40000.0, c = 2000.0 }\n",
     "law = { k = 40000.0, c = 2000.0 }\n", "stations[1].wheel_mass: missing"),
    ("wheel_mass = 60.0\nlaw = { k = 40000.0, c = 2000.0 }\n",
     "wheelmass = 60.0\nlaw = { k = 40000.0, c = 2000.0 }\n", "unknown key 'wheelmass'"),
    ("a = -1.3", "a = 0.9", "wheel 2 overlaps wheel 1"),
    ("a = -1.3", "a = -2.5", "outside the hull"),
    ("a = -1.3", "a = 1.5", "front to rear"),
    ("radius = 0.4", "radius = 0.0", "contact.radius: must be positive"),
    ('model = "point"', 'model = "pointy"', "contact.model: 'pointy' is not one of"),
    ("type = \"rigid\"\na = 0.5\n", "type = \"rigid\"\n", "seat.a: missing"),
    ("law = { k = 40000.0, c = 2000.0 }\n[[models.I.stations]]",
     "law = { k = 40000.0, c = -2000.0 }\n[[models.I.stations]]", "law.c: must not be negative"),
    ("x = [-0.1, 0.0, 0.1]", "x = [-0.1, 0.1, 0.0]", "x must increase strictly"),
    ('source = "made up for the test"\n', "", "estimates[1].source: missing"),
    ('default_model = "I"', 'default_model = "IV"', "unknown model 'IV'"),
    ("[models.I]\n", "[models.I]\ntrack = \"2\"\n", "a track model needs a [track] section"),
    ('name = "two-axle"', 'extends = "nowhere.toml"\nname = "two-axle"', "cannot read vehicle file"),
    ('name = "two-axle"', 'extends = "/dev/zero"\nname = "two-axle"', "not a regular file"),
    ('type = "vertical"\na = 1.2', 'type = ["vertical"]\na = 1.2', "must be a string"),
    ("law = { k = 40000.0, c = 2000.0 }\n[[models.I.stations]]",
     "law = { k = 40000.0, c = 2000.0, upper_from_static = true }\n[[models.I.stations]]",
     "needs upper_limit"),
    ("type = \"rigid\"\na = 0.5", "type = \"rigid\"\na = 5e5", "seat.a: 500000.0 is outside"),
    ("law = { k = 40000.0, c = 2000.0 }\n[[models.I.stations]]",
     "law = { k = 40000.0, c = 1e300 }\n[[models.I.stations]]", "law.c: 1e+300 is outside"),
    ("mass = 1000.0", "mass = 1000000000.0", "outside the physical range"),
    ("[models.I]\n", "[models.II]\nstations = \"IV\"\n[models.I]\n",
     "models.II.stations: 'IV' is not a MODEL of this file"),
    ('model = "point"\nradius = 0.4', 'model = "point"\nradius = 0.4\ndamping_law = "chord"',
     "contact.damping_law: 'chord' is not one of patch-deflection"),
    ("y = [-4000.0, 0.0, 4000.0]", "y = [-4e12, 0.0, 4000.0]", "outside the physical range"),
]


@pytest.mark.parametrize("old, new, fragment", MISTAKES, ids=[m[2][:30] for m in MISTAKES])
def test_a_mistake_in_a_vehicle_file_gives_one_line_and_exit_2(tmp_path, capsys, old, new,
                                                               fragment):
    assert old in SMALL
    path = write(tmp_path, SMALL.replace(old, new, 1))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err
    assert str(path) in err or "cannot read" in err


def trailing_arm(b_t=-0.1, extra=""):
    """SMALL with its front station a trailing arm."""
    return SMALL.replace("""type = "vertical"
a = 1.2
b = -0.2
wheel_mass = 60.0
law = { k = 40000.0, c = 2000.0 }""", f"""type = "trailing-arm"
a_t = 1.4
b_t = {b_t}
arm_length = 0.3
arm_inertia = 2.0
wheel_mass = 60.0
torsion = {{ k = 9000.0 }}
{extra}""")


def test_a_trailing_arm_that_cannot_reach_the_ground_is_refused(tmp_path, capsys):
    path = write(tmp_path, trailing_arm(b_t=0.3))
    assert main(["modes", str(path)]) == 2
    assert "cannot put a wheel" in capsys.readouterr().err


HYDROGAS = "hydrogas = { a_s = 1.0, b_s = -0.1, S_a = 0.2, xi_deg = 39.0, law = { %s } }"


@pytest.mark.parametrize("extra, fragment", [
    (HYDROGAS % "n = 1.6", "law.n: must lie in 1.0 .. 1.4"),
    (HYDROGAS % "rate_ratio = 0.0", "law.rate_ratio: must be positive"),
    (HYDROGAS % "volume = 1.0", "unknown key 'volume'"),
    (HYDROGAS % "" + "\nshock = { a_s = 1.0, b_s = -0.1, S_a = 0.2, xi_deg = 39.0, law = { c = 1.0 } }",
     "has both a shock and a hydrogas unit"),
], ids=["exponent", "rate", "key", "both"])
def test_a_mistake_in_a_hydrogas_unit_gives_one_line(tmp_path, capsys, extra, fragment):
    path = write(tmp_path, trailing_arm(extra=extra))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err


def test_static_c_g_height_is_the_files_measured_height(tmp_path):
    """The zero-force c.g. height Y_cg0 is found so that the static one is cg_height."""
    from ridsim_sym import pipeline
    case = pipeline.prepare(str(write(tmp_path, SMALL)), "flat")
    settled = pipeline.equilibrium(case)
    assert pipeline._output(case, settled.q, "hull_cg_height") == pytest.approx(0.8, abs=1e-9)
    Y_cg0 = case.p[case.model.parameters.names.index("Y_cg0")]
    # by hand: the c.g. splits 1000 kg 52:48 between the axles at +1.2 and -1.3 m; front rate
    # 40 kN/m, rear 80 kN/m (k plus the table's slope); tyres 612 913 N/m take the wheels too
    g, K_tyre = 9.81, 612_913.0
    front = 520 * g / 40_000 + 580 * g / K_tyre
    rear = 480 * g / 80_000 + 540 * g / K_tyre
    sink = (1.3 * front + 1.2 * rear) / 2.5
    assert Y_cg0 - 0.8 == pytest.approx(sink, rel=0.01)   # small-angle pitch: 1 % is plenty


ONE_STATION = SMALL[:SMALL.index("[[models.I.stations]]", SMALL.index("[[models.I.stations]]") + 5)]
ONE_STATION += SMALL[SMALL.index("[[estimates]]"):]


@pytest.mark.parametrize("text, fragment", [
    (ONE_STATION, "the hull settles pitched"),
    (SMALL.replace("bottom = -0.3", "bottom = -0.95"), "bottom is 0.2"),
    (SMALL.replace("law = { k = 40000.0, c = 2000.0 }", "law = { }", 1).replace(
        'law = { k = 40000.0, c = 2000.0, spring = { x = [-0.1, 0.0, 0.1], y = [-4000.0, 0.0, '
        '4000.0], source = "test" } }', "law = { }"), "cannot stand on flat ground"),
], ids=["one station", "hull under the ground", "empty law"])
def test_a_vehicle_that_cannot_stand_is_refused(tmp_path, capsys, monkeypatch, text, fragment):
    """Before, both gave exit 0: an 'equilibrium' with the hull tipped over its only station
    (about 80°), or resting under the ground, and modes of it."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
    path = write(tmp_path, text)
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err and str(path) in err, err


def test_input_files_that_are_not_vehicle_files_give_one_line(tmp_path, capsys):
    """Bytes that are not UTF-8, a TOML array nested 5 000 deep (the parser's recursion), an
    `extends` chain of 1 200 files, a folder."""
    bad_byte = tmp_path / "latin1.toml"
    bad_byte.write_bytes(SMALL.replace("two-axle test vehicle", "v\xe9hicule").encode("latin-1"))
    deep = write(tmp_path, "a = " + "[" * 5000 + "]" * 5000 + "\n" + SMALL, "deep.toml")
    write(tmp_path, SMALL, "link0.toml")
    for k in range(1, 1200):
        write(tmp_path, f'extends = "link{k - 1}.toml"\n', f"link{k}.toml")
    for path, fragment in [(bad_byte, "not UTF-8"), (deep, "nested too deeply"),
                           (tmp_path / "link1199.toml", "more than 16 files"),
                           (tmp_path, "Is a directory")]:
        assert main(["modes", str(path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and fragment in err, err


@pytest.mark.parametrize("track, options, fragment", [
    ("stiffness = 1e-300", [], "track.stiffness: 1e-300 is outside"),
    ("sprocket = [inf, -0.4, 0.24]", [], "track.sprocket: must be [a, b, radius]"),
    ("idler = [-2.0, -0.5, 50.0]", [], "track.idler: radius = 50.0 is outside"),
    ('rests_on_wheels = "yes"', [], "track.rests_on_wheels: must be true or false, got 'yes'"),
    ("strand_supports = [4, 3]", [], "track.strand_supports: must be road wheel numbers"),
    ("strand_supports = [3, 7]", [], "strand_supports: road wheel 7, but MODEL III has 5"),
])
def test_a_track_out_of_physical_range_is_refused(tmp_path, capsys, track, options, fragment):
    path = write(tmp_path, f'extends = "{bundled()["m113a1-B"]}"\n[track]\n{track}\n')
    assert main(["modes", str(path), *options]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err, err


def test_a_beam_without_inertia_is_refused(tmp_path, capsys):
    """A zero beam inertia made the mass matrix singular (a traceback in the solve)."""
    m923 = (bundled()["m923"]).read_text()
    path = write(tmp_path, m923.replace("beam_inertia = 19.4", "beam_inertia = 0.0"))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "beam_inertia: must be positive" in err, err


def test_the_vehicle_file_reference_is_generated_from_the_schema(capsys):
    """docs/vehicle_file.md is `ridsim schema`'s output: this fails when the schema changes
    and the document was not regenerated (ridsim schema > docs/vehicle_file.md)."""
    from pathlib import Path

    from ridsim_sym.vehicles.files import RANGES, schema_markdown
    reference = Path(__file__).resolve().parents[1] / "docs" / "vehicle_file.md"
    assert reference.read_text() == schema_markdown() + "\n"
    assert main(["schema"]) == 0 and capsys.readouterr().out == reference.read_text()
    for key in ("wheel_mass", "arm_length", "pretension", "upper_from_static"):
        assert f"| `{key}` |" in reference.read_text()
    assert f"{RANGES['mass'][1]:g}" in reference.read_text()


def test_params_lists_what_set_accepts_and_marks_the_static_set_up(tmp_path, capsys):
    path = write(tmp_path, SMALL)
    assert main(["params", str(path), "--json"]) == 0
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)["parameters"]}
    assert rows["m_h"]["value"] == 1000.0 and rows["m_h"]["unit"] == "kg"
    assert rows["Y_cg0"]["set_up_at_static"] and not rows["m_h"]["set_up_at_static"]
    assert main(["simulate", str(path), "--set", "m_h=1200", "--t-end", "0.1", "--out",
                 str(tmp_path / "a.h5"), "--json"]) == 0                  # a name it listed
    assert main(["params", "no-such-vehicle"]) == 2


def _toml(value) -> str:
    """A value as TOML (inline tables): enough to write a resolved station back out."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"


@pytest.mark.parametrize("name", ["m113a1-A", "m113a1-B"])
def test_shared_units_assemble_the_model_the_written_out_stations_do(name, tmp_path):
    """The M113A1 files state each suspension unit once ([units.NAME]); the same file with
    every station written out in full (the units expanded here, independently of the loader)
    gives the same spec and the same assembled equations (M, F and the energy, symbol for
    symbol) in every MODEL. The stations are still the thesis's: Table 5.1's torsion bar
    centres, Table 5.2's rate, shock absorbers at stations 1 and 5."""
    import tomllib

    from ridsim_sym.components import course
    from ridsim_sym.core.assembly import assemble
    from ridsim_sym.vehicles import vehicle, vehicle_path
    from ridsim_sym.vehicles.files import load
    path = vehicle_path(name)
    raw = tomllib.loads(path.read_text())
    units = raw["units"]

    def expand(table):
        out = expand(units[table["unit"]]) if "unit" in table else {}
        for key, value in table.items():
            if key == "unit":
                continue
            nested = isinstance(value, dict) and isinstance(out.get(key), dict)
            out[key] = expand({**out[key], **value}) if nested else value
        return out

    lines = []
    for key, value in raw.items():
        if not isinstance(value, (dict, list)):
            lines.append(f"{key} = {_toml(value)}")
    for key in ("hull", "seat", "contact", "track"):
        lines += [f"[{key}]"] + [f"{k} = {_toml(v)}" for k, v in raw[key].items()]
    for model, variant in raw["models"].items():
        lines.append(f"[models.{model}]")
        lines += [f"{k} = {_toml(v)}" for k, v in variant.items() if k != "stations"]
        stations = variant["stations"]
        if isinstance(stations, str):                   # another MODEL's stations, by name
            stations = raw["models"][stations]["stations"]
        lines.append("stations = [" + ", ".join(_toml(expand(s)) for s in stations) + "]")
    written = tmp_path / f"{name}.toml"
    written.write_text("\n".join(lines) + "\n")
    spec, again = load(path), load(written)
    for key in ("file", "estimates"):
        spec.pop(key, None), again.pop(key, None)
    assert json.dumps(spec, sort_keys=True) == json.dumps(again, sort_keys=True)
    # the units' economy: the file's stations and units (its [[estimates]] and comments left
    # out, as the written-out file has none) are at most half the stations written out
    text = path.read_text()
    stated = [line for line in text[:text.index("\n[[estimates]]")].splitlines()
              if line.strip() and not line.lstrip().startswith("#")]
    assert len("\n".join(stated)) <= len(written.read_text()) / 2
    for model in raw["models"]:
        ours, theirs = (assemble(vehicle(str(f), course("flat"), model=model).model)
                        for f in (path, written))
        for part in ("M", "F", "energy"):
            assert str(getattr(ours, part)) == str(getattr(theirs, part)), (model, part)
    stations = spec["models"]["III"]["stations"]
    a_t = {"m113a1-A": [1.699, 1.026, 0.376, -0.307, -0.975]}.get(
        name, [1.619, 0.946, 0.296, -0.387, -1.055])
    assert [s["a_t"] for s in stations] == a_t
    assert all(s["torsion"]["k"] == 9884.0 for s in stations)
    assert [("shock" in s) for s in stations] == [True, False, False, False, True]


@pytest.mark.parametrize("units, station, fragment", [
    ("", 'unit = "spring"', "unknown unit 'spring'"),
    ('[units.a]\nunit = "b"\n[units.b]\nunit = "a"\n', 'unit = "a"', "starts from itself (a -> b -> a)"),
    ("units = 3\n", 'unit = "a"', "units: must be tables")])
def test_a_bad_unit_reference_gives_one_line(tmp_path, capsys, units, station, fragment):
    text = SMALL.replace('type = "vertical"\na = 1.2', f'{station}\ntype = "vertical"\na = 1.2', 1)
    path = write(tmp_path, (units if units.startswith("units =") else "") + text
                 + ("" if units.startswith("units =") else units))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert fragment in err and len(err.strip().splitlines()) == 1


def test_a_hull_whose_mass_and_inertia_are_not_one_hulls_is_refused(tmp_path, capsys):
    """The trap: a 4 kg hull (tonnes typed as kg) with a 1000 kg hull's pitch inertia was
    accepted and gave a 54 Hz "hull" mode. Its radius of gyration against its length says
    which number is off."""
    path = write(tmp_path, SMALL.replace("mass = 1000.0", "mass = 4.0", 1))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert "4 kg hull" in err and "tonnes" in err and err.count("\n") == 1


def test_a_hull_nothing_holds_in_pitch_is_refused_with_the_likely_cause(tmp_path, capsys,
                                                                        monkeypatch):
    """One station under the c.g.: the hull balances on it (an unstable pitch, or a free one
    at 0 Hz). `modes` says so with the likely cause instead of listing the mode silently."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
    text = ONE_STATION.replace("a = 1.2", "a = 0.0", 1)
    assert "a = 0.0" in text
    assert main(["modes", str(write(tmp_path, text))]) == 2
    err = capsys.readouterr().err
    assert "theta_h" in err and "one station" in err and err.count("\n") == 1


def test_a_hull_free_to_pitch_is_warned_about(tmp_path, capsys, monkeypatch):
    """One station under the c.g. at its height: the hull stands in neutral balance, its pitch
    a 0 Hz mode. `modes` lists it and warns with the likely cause (a run would drift)."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
    text = ONE_STATION.replace("a = 1.2", "a = 0.0", 1).replace("b = -0.2", "b = 0.0", 1)
    assert main(["modes", str(write(tmp_path, text))]) == 0
    err = capsys.readouterr().err
    assert "ridsim: warning:" in err and "the hull's pitch is free" in err and "one station" in err


def test_a_far_too_soft_spring_is_named_in_the_files_terms(tmp_path, capsys, monkeypatch):
    """A 40 N/m spring (kN/m meant) failed as 'parameter Y_cg0 = 123 m is outside its valid
    range': an internal name, no file, no fix. Now the station and its unit are named."""
    monkeypatch.setenv("RIDSIM_COMPILE", "0")
    path = write(tmp_path, SMALL.replace("k = 40000.0", "k = 40.0", 1))
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert "models.I.stations[1]" in err and "far too soft" in err and "Y_cg0" not in err
    assert str(path) in err and err.count("\n") == 1


@pytest.mark.parametrize("value", ["1e-300", "2.0", "500.0"])
def test_a_top_speed_no_search_can_use_is_refused(tmp_path, capsys, value):
    """max_speed_kmh = 1e-300 or 2 was accepted, and nrmm then 'found 7.1 km/h' above it."""
    path = write(tmp_path, "max_speed_kmh = " + value + "\n" + SMALL)
    assert main(["modes", str(path)]) == 2
    err = capsys.readouterr().err
    assert "max_speed_kmh" in err and "outside the physical range 5 .. 180" in err


def test_booleans_in_a_curve_table_are_refused(tmp_path, capsys):
    """true/false inside a force table were read as 1 and 0."""
    text = SMALL.replace("y = [-4000.0, 0.0, 4000.0]", "y = [-4000.0, false, 4000.0]", 1)
    assert text != SMALL
    assert main(["modes", str(write(tmp_path, text))]) == 2
    assert "true/false found" in capsys.readouterr().err


@pytest.mark.parametrize("where", ["[contact]", "[models.III]"])
def test_the_contact_damping_law_reaches_every_radial_spring_contact(tmp_path, where):
    """`damping_law` in [contact], or in one MODEL's table, sets the law of every continuous
    radial spring that MODEL declares: the five road wheels, the sprocket and the idler (their
    functions carry the law's name; the law itself is tested in test_contact_kernel.py)."""
    from ridsim_sym import pipeline
    from ridsim_sym.vehicles import vehicle_path
    section = ('[contact]\ndamping_law = "terrain-midpoint"\n' if where == "[contact]" else
               '[models.III]\ndamping_law = "terrain-midpoint"\n')
    path = write(tmp_path, f'extends = "{vehicle_path("m113a1-B")}"\nname = "midpoint"\n'
                           + section)
    for vehicle, model, midpoint in ((path, "III", 7), (path, "II", 7 * (where == "[contact]")),
                                     ("m113a1-B", "III", 0)):
        case = pipeline.prepare(str(vehicle), "half-round-6in", model=model, compile_c=False)
        names = [c.function.name() for c in case.vehicle.model.calls
                 if c.function.name().startswith("contact_adaptive_spring")]
        assert len(names) == 7
        assert sum("_midpoint" in n for n in names) == midpoint, (vehicle, model, names)
