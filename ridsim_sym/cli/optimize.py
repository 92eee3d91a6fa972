"""`optimize`: suspension design by optimisation, from a problem file (docs/problem_file.md),
resumable from its archive."""
from __future__ import annotations

from pathlib import Path

from .options import executor_options, json_option, make_executor, progress_bar, to_json


def add(sub):
    optimize = sub.add_parser("optimize", help="suspension design by optimisation: the best "
                                               "design of a problem file, or the front of two "
                                               "objectives")
    optimize.add_argument("problem", help="the design problem (TOML; `ridsim schema "
                                          "--problem` describes it)")
    executor_options(optimize, "design evaluation")
    optimize.add_argument("--out", default=None,
                          help="archive of every evaluation (default "
                               "results/optimize_NAME.h5; the CSV and figure beside it); an "
                               "interrupted job resumes from it")
    optimize.add_argument("--overlay", default=None, metavar="F.toml",
                          help="the optimum as an overlay vehicle file that extends the "
                               "original (default: NAME.design.toml beside the archive)")
    optimize.add_argument("--force", action="store_true",
                          help="replace an existing overlay file")
    json_option(optimize)


def cmd_optimize(args):
    from ..errors import InputError
    from ..io.archive import check_target, check_writable
    from ..optimize import load_problem, optimize, outputs_of, write_outputs
    problem = load_problem(args.problem)
    out = Path(args.out or f"results/optimize_{problem.name}.h5")
    check_target(out)
    for path in outputs_of(out).values():
        check_writable(path, "--out")
    if args.overlay is not None:
        overlay = Path(args.overlay)
        check_writable(overlay, "--overlay")
        if overlay.suffix != ".toml":
            raise InputError(f"--overlay {overlay}: an overlay vehicle file ends in .toml")
        if overlay.exists() and not args.force:
            raise InputError(f"--overlay {overlay} exists: give --force to replace it")
    executor = make_executor(args)
    bar = progress_bar(args, unit="design", desc="designs")

    def told(done, total):
        if bar is not None:
            bar.total = max(total, done)
            bar.update(done - bar.n)

    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        report = optimize(problem, out, executor, told)
    finally:
        if bar is not None:
            bar.close()
    command = "ridsim optimize " + " ".join(
        [args.problem] + (["--out", str(out)] if args.out else []))
    report.update(write_outputs(problem, report, out, args.overlay, args.force, command))
    if args.json:
        print(to_json(report))
        return
    print(_text(problem, report))


def _text(problem, report) -> str:
    lines = [f"{problem.name}: {report['algorithm']} ({report['why']})",
             f"  {report['evaluations']} evaluations recorded ({report['ran']} run now, "
             f"{report['kept']} from the archive) in {report['wall_s']:.0f} s on "
             f"{report['executor']}"]
    names = [v.name for v in problem.variables]
    for solved in report["models"]:
        label = f"MODEL {solved['model']}" if solved["model"] else "the vehicle"
        if "optimum" in solved:
            best, base = solved["optimum"], solved["baseline"]
            lines.append(f"  {label}: {solved['designs']} designs; {solved['message']}")
            lines.append("    " + ", ".join(f"{n} {base['x'][n]:.4g} -> {best['x'][n]:.4g}"
                                            for n in names))
            for key, value in best["values"].items():
                was = base["values"][key]
                lines.append(f"    {key}: {was:.4g} -> {value:.4g}")
            for c in best["constraints"]:
                state = ("active" if c["active"] else "met") if c["met"] else "VIOLATED"
                lines.append(f"    constraint {c['key']} = {c['value']:.4g} "
                             f"(min {c['min']}, max {c['max']}): {state}")
        else:
            lines.append(f"  {label}: {solved['designs']} designs, {len(solved['front'])} on "
                         "the front")
            for point in solved["front"]:
                lines.append("    " + ", ".join(f"{n} {point['x'][n]:.4g}" for n in names)
                             + ": " + ", ".join(f"{k} {v:.4g}" for k, v in
                                                point["values"].items()))
    if "best_model" in report and len(report["models"]) > 1:
        lines.append(f"  best: MODEL {report['best_model']}")
    for key in ("archive", "csv", "figure", "overlay"):
        if key in report:
            lines.append(f"  {key}: {report[key]}")
    return "\n".join(lines)
