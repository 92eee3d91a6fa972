"""`ridsim schema --json-schema`: the vehicle and study files as JSON Schemas (draft 2020-12)
that an editor can validate TOML against. The bundled files validate, and mistakes the loaders
refuse are refused by the schemas too."""
import copy
import json
import tomllib
from pathlib import Path

import pytest

from ridsim_sym.cli import main
from ridsim_sym.vehicles import bundled
from models import example_files

jsonschema = pytest.importorskip("jsonschema")
ROOT = Path(__file__).resolve().parents[1]


def validator(capsys, which):
    assert main(["schema", "--json-schema", which]) == 0
    schema = json.loads(capsys.readouterr().out)
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def test_every_bundled_and_example_vehicle_file_validates(capsys):
    check = validator(capsys, "vehicle")
    files = list(bundled().values()) + example_files("vehicle")
    assert len(files) >= 9
    for path in files:
        errors = [e.message for e in check.iter_errors(tomllib.loads(path.read_text()))]
        assert not errors, (path.name, errors[:3])


def test_every_example_problem_file_validates(capsys):
    check = validator(capsys, "problem")
    files = example_files("problem")
    assert len(files) >= 4
    for path in files:
        errors = [e.message for e in check.iter_errors(tomllib.loads(path.read_text()))]
        assert not errors, (path.name, errors[:3])


@pytest.mark.parametrize("mistake", [
    lambda d: d["models"]["III"]["stations"][0].update(arm_lenght=0.3),     # a typo
    lambda d: d["models"]["III"]["stations"][0].update(type="hover"),       # no such type
    lambda d: d["hull"].update(mass=-3660.0),
    lambda d: d["contact"].update(radius=304.8),                            # millimetres
    lambda d: d["seat"].update(type="bucket"),
    lambda d: d.update(colour="green"),
    lambda d: d["units"]["a1-unit"]["law"]["spring"].update(x=[True, 1.0]),
    lambda d: d["track"].update(sprocket=[1.981, -0.406]),
])
def test_what_the_loader_refuses_the_schema_refuses(capsys, tmp_path, mistake):
    check = validator(capsys, "vehicle")
    data = tomllib.loads(bundled()["m113a1-B"].read_text())
    assert not list(check.iter_errors(data))
    broken = copy.deepcopy(data)
    mistake(broken)
    assert list(check.iter_errors(broken))


def test_a_file_that_extends_another_says_only_what_differs(capsys):
    check = validator(capsys, "vehicle")
    assert not list(check.iter_errors({"extends": "m113a1-B.toml", "name": "m113a1-E",
                                       "track": {"pretension": 9000.0}}))
    assert list(check.iter_errors({"extends": "m113a1-B.toml", "hull": {"mass": 0.0}}))
    assert list(check.iter_errors({"name": "alone"}))           # without extends: incomplete


def test_the_bundled_studies_validate_and_a_bad_one_does_not(capsys):
    check = validator(capsys, "study")
    studies = sorted((ROOT / "ridsim_sym" / "studies").glob("*.toml"))
    assert studies
    for path in studies:
        data = tomllib.loads(path.read_text())
        assert not list(check.iter_errors(data)), path.name
    bad = tomllib.loads(studies[0].read_text())
    bad.setdefault("vary", {})["method"] = "random"
    assert list(check.iter_errors(bad))
