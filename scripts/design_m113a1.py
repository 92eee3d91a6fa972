"""The worked design problem of docs/design_m113a1.md, and the document itself.

Runs (resuming from the archives under --results, so a second run only rewrites the text):
  1. examples/design-m113a1-b.toml: config B's highest LETE48 ride-limiting speed, its 10-inch
     shock limit not below the baseline's, over the torsion bar rate, the shock level and the
     shock placement (MODEL III, III-shocks-125, III-shocks-all);
  2. examples/design-m113a1-b-front.toml: the front between the two limits (NSGA-II);
  3. the thesis's sec 5.4 findings, one factor at a time, as limiting speeds;
  4. examples/design-sfav.toml: the SFAV's bump peak (sec 6.3's sentence).

    .venv/bin/python scripts/design_m113a1.py [--results results/design] [--workers 2]
"""
import argparse
import json
import sys
import time
from pathlib import Path

from ridsim_sym.cli import main as ridsim
from ridsim_sym.solvers.executors import LocalPool

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "design_m113a1.md"
RIDE, SHOCK = "ride_limit_kmh[lete48]", "shock_limit_kmh[half-round:10in]"
WINDUP = "static_output[torsion?_deflection]"


def optimize(problem, results, workers):
    """The report of `ridsim optimize PROBLEM --json`, and its wall time."""
    name = Path(problem).stem
    out = results / f"{name}.h5"
    start = time.perf_counter()
    import contextlib
    import io
    text = io.StringIO()
    with contextlib.redirect_stdout(text):
        code = ridsim(["optimize", str(problem), "--out", str(out), "--workers", str(workers),
                       "--overlay", str(results / f"{name}.design.toml"), "--force", "--json",
                       "-q"])
    if code != 0:
        sys.exit(f"ridsim optimize {problem} failed ({code})")
    return json.loads(text.getvalue()), time.perf_counter() - start


def limit_job(job):
    from ridsim_sym import speeds
    found = speeds.limiting_speed("m113a1-B", job["course"], job["kind"], (5.0, 60.0),
                                  model=job["model"], overrides=job["overrides"])
    return found.speed_kmh


def findings(workers):
    """Sec 5.4's findings as limiting speeds, one factor at a time from the baseline."""
    jobs = []
    for label, model, overrides in [
            ("torsion bars 7 500 N m/rad (sec 5.4.2's softer)", "III",
             {f"torsion{k}_k": 7500.0 for k in range(1, 6)}),
            ("torsion bars 9 884 N m/rad (the vehicle's)", "III", {}),
            ("torsion bars 12 000 N m/rad (the stiffer)", "III",
             {f"torsion{k}_k": 12000.0 for k in range(1, 6)}),
            ("shock level x0.5", "III", {f"shock{k}_damper_scale": 0.5 for k in (1, 5)}),
            ("shock level x2", "III", {f"shock{k}_damper_scale": 2.0 for k in (1, 5)}),
            ("shocks at 1, 2, 5", "III-shocks-125", {}),
            ("shocks at every station", "III-shocks-all", {}),
            ("hydrogas at 1, 2, 5", "III-hydrogas-125", {}),
            ("hydrogas at every station", "III-hydrogas-all", {})]:
        for kind, course in (("ride", "lete48"), ("shock", "half-round:10in")):
            jobs.append({"label": label, "model": model, "overrides": overrides,
                         "kind": kind, "course": course})
    answers = dict(LocalPool(workers).map_unordered(limit_job, jobs))
    rows = {}
    for index, job in enumerate(jobs):
        rows.setdefault(job["label"], {})[job["kind"]] = answers[index]
    return rows


def ran(report) -> str:
    """What a job ran in this script's run and what it took from its archive."""
    if report["kept"] == 0:
        return "all run in this script's run"
    return (f"{report['ran']} run in this script's run, {report['kept']} replayed from the "
            "archive: the times below are then the replay's")


def fmt(value, digits=1):
    return "above 60" if value is None else f"{value:.{digits}f}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default="results/design")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    results = Path(args.results)
    results.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    worked, worked_s = optimize(ROOT / "examples/design-m113a1-b.toml", results, args.workers)
    front, front_s = optimize(ROOT / "examples/design-m113a1-b-front.toml", results,
                              args.workers)
    t0 = time.perf_counter()
    found = findings(args.workers)
    findings_s = time.perf_counter() - t0
    sfav, sfav_s = optimize(ROOT / "examples/design-sfav.toml", results, args.workers)
    total_s = time.perf_counter() - start
    DOC.write_text(document(worked, worked_s, front, front_s, found, findings_s, sfav, sfav_s,
                            total_s))
    print(f"wrote {DOC} ({total_s / 60:.1f} min)")


def document(worked, worked_s, front, front_s, found, findings_s, sfav, sfav_s, total_s):
    lines = ["# Suspension design by optimisation: the M113A1 worked problem", "",
             "Generated by `scripts/design_m113a1.py` (the figures are its run's; do not edit "
             "by hand). `ridsim optimize PROBLEM.toml` (docs/problem_file.md) solves a design "
             "problem; the problems here are in `examples/`.", ""]
    lines += ["## The problem", "",
              "Config B, MODEL III and its shock-placement variants (sec 5.4.3): the highest "
              "ride-limiting speed on LETE48 (6 W absorbed power, the stationary part of each "
              "run) such that the shock-limiting speed over the 10\" half-round (2.5 g seat "
              "peak) does not fall below the baseline design's and the arms' static wind-up "
              "stays within 10 % of the vehicle's (0.317 rad: the model places the jounce "
              "stops from the static position, so a softer bar would otherwise cost no "
              "travel), over the torsion bar rate "
              "(one factor on every station's K_T, bounds 0.7-1.3), the level of the inclined "
              "shock absorbers (SHOCK_INCLINED's curve, 0.5-2) and where the shocks are (1, 5 "
              "/ 1, 2, 5 / every station: a discrete choice, solved for each and the best "
              "kept). `examples/design-m113a1-b.toml`.", "",
              f"Algorithm: {worked['algorithm']} — {worked['why']}. A limiting speed is found "
              "by a search to 0.2 km/h, so it moves in steps as the design changes: no "
              "gradient exists to follow, and a derivative-free method with a trust region "
              "that shrinks to the step's size is the fitting one.", ""]
    lines += ["| shock placement (MODEL) | designs | torsion bar rate | shock level | ride "
              "limit, km/h (baseline -> optimum) | 10\" shock limit, km/h | static wind-up, "
              "rad | constraints |", "|---|---|---|---|---|---|---|---|"]
    for m in worked["models"]:
        base, best = m["baseline"], m["optimum"]
        shock, windup = best["constraints"]
        states = ", ".join(("active" if c["active"] else "met") if c["met"] else "violated"
                           for c in best["constraints"])
        lines.append(f"| {m['model']} | {m['designs']} | {best['x']['torsion_bar_rate']:.3f} | "
                     f"{best['x']['shock_level']:.3f} | {fmt(base['values'][RIDE])} -> "
                     f"{fmt(best['values'][RIDE])} | {fmt(base['values'][SHOCK])} -> "
                     f"{fmt(best['values'][SHOCK])} (min {shock['min']:.1f}) | "
                     f"{base['values'][WINDUP]:.3f} -> {best['values'][WINDUP]:.3f} | "
                     f"{states} |")
    best = worked["optimum"]
    lines += ["", f"Best: MODEL {worked['best_model']}, torsion bar rate x"
              f"{best['x']['torsion_bar_rate']:.3f}, shock level x{best['x']['shock_level']:.3f}:"
              f" ride limit {fmt(best['values'][RIDE])} km/h against the vehicle's "
              f"{fmt(worked['models'][0]['baseline']['values'][RIDE])} (MODEL III as built). "
              f"{worked['evaluations']} evaluations (a limit search or the statics each; "
              f"{ran(worked)}), {worked_s / 60:.1f} min on two cores (each design's searches "
              "in parallel). The overlay "
              "vehicle file that `extends` m113a1-B with this design is "
              "`results/design/design-m113a1-b.design.toml`.", ""]
    lines += ["## The front", "",
              "The same variables and wind-up constraint on MODEL III, both limits "
              "maximised: NSGA-II (pymoo), 12 "
              f"designs a generation for 8 generations ({front['evaluations']} evaluations, "
              f"{ran(front)}; {front_s / 60:.1f} min; `examples/design-m113a1-b-front.toml`, "
              "the CSV and figure beside the archive).",
              "The front is taken over every feasible MODEL III design either job evaluated "
              "(NSGA-II's and the single-objective search's), each limit to 0.1 km/h (half "
              "the searches' tolerance: designs closer than that are one point, the first "
              "found kept); its non-dominated designs:",
              "", "| torsion bar rate | shock level | ride limit, km/h | 10\" shock limit, km/h "
              "| static wind-up, rad | found by |", "|---|---|---|---|---|---|"]
    for point in best_front(front, worked):
        lines.append(f"| {point['torsion_bar_rate']:.3f} | {point['shock_level']:.3f} "
                     f"| {fmt(point[RIDE])} | {fmt(point[SHOCK])} | {point[WINDUP]:.3f} | "
                     f"{point['found_by']} |")
    base = front["models"][0]["baseline"]["values"]
    lines += ["", f"The baseline (x1, x1): {fmt(base[RIDE])} and {fmt(base[SHOCK])} km/h.", ""]
    lines += ["## Sec 5.4's findings, checked", "",
              "The thesis answers design questions one parameter at a time, by the ride "
              "quality at fixed speeds (Figs 5.34-5.45). Here each is the two limiting "
              "speeds, one factor changed from config B MODEL III "
              f"({findings_s / 60:.1f} min):", "",
              "| design | LETE48 ride limit, km/h | 10\" shock limit, km/h |", "|---|---|---|"]
    for label, row in found.items():
        lines.append(f"| {label} | {fmt(row['ride'])} | {fmt(row['shock'])} |")
    lines += ["", *verdicts(found, worked), ""]
    s = sfav["models"][0]
    lines += ["## The SFAV (sec 6.3)", "",
              "\"The vehicle suspension system can be optimized ... to reduce the peak level "
              "transmitted at desired vehicle speed\" (sec 6.3), done: the seat peak over the "
              "triangular bump at 20 km/h, least over the spring and damper levels (factors on "
              "both stations' SFAV_SPRINGS and SFAV_DAMPERS, 0.5-1.5 and 0.25-4), the bounce "
              "frequency kept at 1 Hz or above (`examples/design-sfav.toml`; "
              f"{sfav['algorithm']}, {s['designs']} designs, {sfav_s:.0f} s, {ran(sfav)}):", "",
              f"- springs x{s['optimum']['x']['spring_level']:.3f}, dampers "
              f"x{s['optimum']['x']['damper_level']:.3f}: seat peak "
              f"{s['baseline']['values']['seat_peak_g[triangle-bump@20kmh]']:.3f} -> "
              f"{s['optimum']['values']['seat_peak_g[triangle-bump@20kmh]']:.3f} g; bounce "
              f"{s['baseline']['values']['frequency_hz[mode1]']:.3f} -> "
              f"{s['optimum']['values']['frequency_hz[mode1]']:.3f} Hz.", ""]
    lines += ["## Cost", "",
              f"All of the above in {total_s / 60:.1f} min on two cores (2026-12-21, warm "
              "compile cache); the worked problem alone in "
              f"{worked_s / 60:.1f} min. A killed `ridsim optimize` started again replays "
              "its algorithm against the evaluations its archive recorded and runs only the "
              "rest (tests/test_optimize.py).", ""]
    return "\n".join(lines)


def best_front(front, worked) -> list[dict]:
    """The non-dominated feasible MODEL III designs of both jobs, each limit rounded to 0.1
    km/h (one design per rounded pair), by ride limit."""
    designs = [dict(zip(("torsion_bar_rate", "shock_level"), row["x"]), **row,
                    found_by="NSGA-II") for row in front["models"][0]["history"]]
    single = next(m for m in worked["models"] if m["model"] == "III")
    designs += [dict(zip(("torsion_bar_rate", "shock_level"), row["x"]), **row,
                     found_by="COBYQA (the worked problem)") for row in single["history"]]
    feasible = [d for d in designs if d["status"] == "ok" and d[WINDUP] <= 0.317
                and d[SHOCK] is not None]
    points = {}
    for d in feasible:
        key = (round(d[RIDE], 1), round(d[SHOCK], 1))
        points.setdefault(key, d)
    keys = list(points)
    kept = [points[k] for k in keys if not any(o[0] >= k[0] and o[1] >= k[1] and o != k
                                               for o in keys)]
    return sorted(kept, key=lambda d: d[RIDE])


def verdicts(found, worked) -> list[str]:
    soft, nominal, stiff = (found[k]["ride"] for k in (
        "torsion bars 7 500 N m/rad (sec 5.4.2's softer)",
        "torsion bars 9 884 N m/rad (the vehicle's)", "torsion bars 12 000 N m/rad (the stiffer)"))
    low, high = found["shock level x0.5"], found["shock level x2"]
    base = found["torsion bars 9 884 N m/rad (the vehicle's)"]
    all_shocks = found["shocks at every station"]["ride"]
    gas125, gas_all = (found[k]["ride"] for k in ("hydrogas at 1, 2, 5",
                                                   "hydrogas at every station"))

    def cmp(a, b):
        a, b = (60.0 if v is None else v for v in (a, b))
        return a - b
    spread = max(cmp(soft, nominal), cmp(soft, stiff), cmp(nominal, stiff), key=abs)
    torsion = ("no effect beyond the limit search's tolerance (0.2 km/h) on its own"
               if abs(spread) <= 0.4 else "holds" if cmp(soft, stiff) > 0.4
               else "does not hold here")
    out = [f"- *A softer torsion bar improves the ride* (sec 5.4.2): ride limit {fmt(soft)} / "
           f"{fmt(nominal)} / {fmt(stiff)} km/h at 7 500 / 9 884 / 12 000 N m/rad: "
           + torsion + ".",
           f"- *Less damping helps over the obstacle but hurts on the random course* (sec "
           f"5.4.3): at half the shock level the 10\" limit is {fmt(low['shock'])} km/h "
           f"(baseline {fmt(base['shock'])}) and the LETE48 limit {fmt(low['ride'])} "
           f"(baseline {fmt(base['ride'])}); at twice it {fmt(high['shock'])} and "
           f"{fmt(high['ride'])}: " + (
               "holds" if cmp(low["shock"], base["shock"]) > 0.2
               and cmp(low["ride"], base["ride"]) < -0.2 else
               "more damping raises both limits here (over the 10-inch obstacle the stops "
               "are struck, and the dampers keep the arms off them)"
               if cmp(high["shock"], base["shock"]) > 0.2 and cmp(high["ride"], base["ride"])
               > 0.2 else "not as stated here") + ".",
           f"- *Shock absorbers at every station improve the ride* (sec 5.4.3): LETE48 limit "
           f"{fmt(all_shocks)} against {fmt(base['ride'])} km/h with shocks at 1 and 5: "
           + ("holds" if cmp(all_shocks, base["ride"]) >= -0.2 else "does not hold here")
           + ".",
           f"- *Hydrogas units at 1, 2 and 5 are as good as at all five* (sec 5.5): LETE48 "
           f"limit {fmt(gas125)} against {fmt(gas_all)} km/h: "
           + ("holds (within 0.5 km/h)" if abs(cmp(gas125, gas_all)) <= 0.5
              else "they differ here") + ".",
           f"- What the optimiser found: MODEL {worked['best_model']}, torsion bar rate "
           f"x{worked['optimum']['x']['torsion_bar_rate']:.3f}, shock level "
           f"x{worked['optimum']['x']['shock_level']:.3f}."]
    return out


if __name__ == "__main__":
    main()
