"""The FMU against `ridsim simulate`: each vehicle exported (`ridsim fmu ... --cs`), validated
by FMPy, simulated by FMPy over the 6" half-round at 14.3 km/h as Model Exchange (FMPy's CVODE)
and as Co-Simulation (the FMU's Dormand-Prince), its ride metrics against the library's run of
the same case, and the times. Prints the Markdown table docs/fmu.md quotes.

    .venv/bin/python scripts/fmu_agreement.py [VEHICLE ...]
"""
import sys
import tempfile
import time
from pathlib import Path

from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from ridsim_sym import pipeline
from ridsim_sym.cli import main
from ridsim_sym.ride.metrics import trace_metrics

ROOT = Path(__file__).resolve().parents[1]
VEHICLES = ["m113a1-B", str(ROOT / "examples/tracked-6.toml"),
            str(ROOT / "examples/wheeled-4axle.toml"), str(ROOT / "examples/two-axle.toml")]
T_END, DT = 2.5, 1 / 150
KEYS = ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2")


def row(vehicle, folder):
    path = Path(folder) / f"{Path(vehicle).stem}.fmu"
    start = time.perf_counter()
    assert main(["fmu", vehicle, "--cs", "--out", str(path), "-q"]) == 0
    built = time.perf_counter() - start
    problems = validate_fmu(str(path))
    case = pipeline.prepare(vehicle, "half-round-6in", speed_kmh=14.3)
    start = time.perf_counter()
    result, _, _, ours = pipeline.run(case, T_END, rtol=1e-6)
    ran = time.perf_counter() - start
    names = list(result.outputs)
    out = {"vehicle": Path(vehicle).stem, "build_s": built, "problems": len(problems),
           "simulate_s": ran}
    for kind, options in (("me", {"fmi_type": "ModelExchange", "relative_tolerance": 1e-6}),
                          ("cs", {"fmi_type": "CoSimulation",
                                  "start_values": {"cs_rtol": 1e-6}})):
        start = time.perf_counter()
        r = simulate_fmu(str(path), stop_time=T_END, output_interval=DT, output=names,
                         **options)
        out[f"{kind}_s"] = time.perf_counter() - start
        theirs = trace_metrics(r["time"], {n: r[n] for n in names})
        out[kind] = max(abs(theirs[k] / ours[k] - 1) for k in KEYS if ours.get(k))
    return out


def main_():
    vehicles = sys.argv[1:] or VEHICLES
    print("| vehicle | FMU built | FMPy problems | `simulate` (rtol 1e-6) | ME: FMPy CVODE "
          "(rtol 1e-6) | largest ME difference | CS (cs_rtol 1e-6) | largest CS difference |")
    print("|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        for vehicle in vehicles:
            r = row(vehicle, folder)
            print(f"| {r['vehicle']} | {r['build_s']:.0f} s | {r['problems']} | "
                  f"{r['simulate_s']:.2f} s | {r['me_s']:.2f} s | {100 * r['me']:.3f} % | "
                  f"{r['cs_s']:.2f} s | {100 * r['cs']:.3f} % |")


if __name__ == "__main__":
    main_()
