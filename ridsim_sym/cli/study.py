"""`sweep` and `report`: a parametric study run (resumable) and its case table and figures."""
from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from .options import StudyProgress, executor_options, json_option, make_executor, to_json


def add(sub):
    sweep = sub.add_parser("sweep", help="run a parametric study (resumes an interrupted one)")
    sweep.add_argument("study", help="study file, or a bundled study's name")
    executor_options(sweep)
    sweep.add_argument("--out", default=None, help="study archive (default results/STUDY.h5)")
    json_option(sweep)
    sweep.add_argument("--max-cases", type=int, default=None,
                       help="run a study of more cases than the default cap (10 000)")
    sweep.add_argument("--retry-failed", action="store_true",
                       help="run again the cases an earlier sweep recorded as failed")

    report = sub.add_parser("report", help="a study archive's case table and figures")
    report.add_argument("archive")
    report.add_argument("--sort", default=None, help="metric to sort by (default: the first)")
    report.add_argument("--figures", default=None,
                        help="folder for the figures (default: beside the archive)")
    json_option(report)


def cmd_sweep(args):
    from ..study import MAX_CASES, load_study, run_study
    if args.max_cases is not None and args.max_cases < 1:
        raise InputError(f"--max-cases must be a positive count, got {args.max_cases}")
    executor = make_executor(args)
    study = load_study(args.study, args.max_cases or MAX_CASES)
    out = args.out or f"results/{study.name}.h5"
    if args.out is None:
        from ..io.archive import check_target
        check_target(out)
    bar = StudyProgress(args)
    try:
        summary = run_study(study, out, executor, args.workers, bar, args.retry_failed)
    finally:
        bar.close()
    if args.json:
        print(to_json(summary))
        return
    print(f"{study.name}: {summary['ok']} cases done, {summary['failed']} failed "
          f"({summary['kept']} kept from an earlier run, {summary['ran']} run now on "
          f"{summary['executor']}, {summary['wall_s']:.0f} s); archive {out}")


def cmd_report(args):
    from ..io import read_study
    from ..plot import study_figures
    from ..study import case_label, case_table
    info = read_study(args.archive)
    table, rows = case_table(info, args.sort)
    folder = Path(args.figures) if args.figures else Path(args.archive).parent
    folder.mkdir(parents=True, exist_ok=True)
    labels = {row["case"]: case_label(row, info["parameters"]) for row in info["rows"]}
    figures = [str(f) for f in study_figures(args.archive, info, labels, folder)]
    summary = {"study": info["name"], "cases_total": info["cases_total"], "rows": rows,
               "table": table, "figures": figures}
    if args.json:
        print(to_json(summary))
        return
    print(summary["table"])
    for figure in summary["figures"]:
        print(f"figure: {figure}")
