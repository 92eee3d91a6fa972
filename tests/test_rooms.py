"""The room rule (DESIGN.md): every import in the package points down the floors below, so
that the kernel, the components and the archive stand without what is built on them. The walk
reads every module's source, so an import inside a function counts as much as one at the top."""
import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "ridsim_sym"

# Lowest first. A module may import its own room (package or top-level module) and any room on a
# lower floor; nothing on its own floor or above.
FLOORS = [
    ("errors",),
    ("(package)", "inputs"),           # ridsim_sym/__init__.py: the version, the errors
    ("core",),                         # the equation kernel: knows nothing about vehicles
    ("schema",),                       # the input files' vocabulary (keys, kinds, ranges)
    ("components",),                   # hull, seat, suspensions, wheels, track, terrain
    ("vehicles",),                     # vehicle files composed of components
    ("ride",),                         # ride metrics over series
    ("io",),                           # archives, and the plain record of a run
    ("plot",),                         # figures of runs and archives
    ("solvers",),                      # equilibrium, modes, integration of any assembled model
    ("pipeline",),                     # a vehicle's jobs end to end
    ("speeds", "sensitivities", "study", "validate", "fmi", "control"),
    ("nrmm", "bands"),
    ("limit_bands", "calibrate", "optimize", "bench"),   # a limit's interval; a fit to the
                                                # user's runs; a design by optimisation; the
                                                # benchmarks (bench --scaling times nrmm jobs)
    ("cli",),                          # the command line: one module per command
    ("__main__",),
]
FLOOR = {room: level for level, rooms in enumerate(FLOORS) for room in rooms}
LOW_ROOMS = ("core", "io", "components")      # the issue-34 guarantee, named on its own


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "(package)"


def imports():
    """(importing module, imported module) for every relative import in the package."""
    edges = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = ("ridsim_sym",) + path.relative_to(PACKAGE).with_suffix("").parts
        package = parts[:-1]
        module = ".".join(parts if parts[-1] != "__init__" else parts[:-1])
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                assert not any(a.name.startswith("ridsim_sym") for a in node.names), (
                    f"{module}: imports the package absolutely; the walk reads relative imports")
            if not isinstance(node, ast.ImportFrom) or not node.level:
                continue
            base = list(package[:len(package) - node.level + 1])
            if node.module:
                edges.append((module, ".".join(base + node.module.split("."))))
                continue
            for alias in node.names:       # `from . import pipeline`: the module, if it is one
                candidate = PACKAGE.joinpath(*base[1:], alias.name)
                named = candidate.with_suffix(".py").exists() or candidate.is_dir()
                edges.append((module, ".".join(base + [alias.name] if named else base)))
    return edges


def test_every_import_points_down_the_floors():
    edges = imports()
    assert len(edges) > 100                                   # the walk found the package
    unknown = {_room(m) for edge in edges for m in edge} - set(FLOOR)
    assert not unknown, f"rooms without a floor (add them to FLOORS): {sorted(unknown)}"
    upward = [f"{a} -> {b}" for a, b in edges
              if _room(a) != _room(b) and FLOOR[_room(b)] >= FLOOR[_room(a)]]
    assert not upward, "imports that do not point down:\n" + "\n".join(upward)


def test_the_kernel_components_and_archive_import_nothing_above_them():
    for room in LOW_ROOMS:
        above = sorted({b for a, b in imports() if _room(a) == room
                        and FLOOR[_room(b)] > FLOOR[room]})
        assert not above, f"{room} imports {above}"
    assert FLOOR["io"] < FLOOR["solvers"]       # reading an archive needs no solver
