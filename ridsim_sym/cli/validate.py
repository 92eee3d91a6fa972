"""`validate`: the calibration set beside the thesis, the field-test predictions and, with
--bands, their prediction bands."""
from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from .options import (StudyProgress, absorbed_power_option, executor_options, json_option,
                      make_executor, progress_bar, seed_number, to_json)


def add(sub):
    validate = sub.add_parser("validate", help="calibration set side by side with the thesis, "
                                               "then predictions for the field-test conditions")
    json_option(validate)
    validate.add_argument("--no-predictions", action="store_true",
                          help="the calibration set only")
    validate.add_argument("--out", default="results/validate.h5", help="HDF5 archive")
    validate.add_argument("--bands", action="store_true",
                          help="prediction bands: a Latin hypercube over the estimates' ranges, "
                               "median and 5-95 %% band of every row, estimates ranked by "
                               "influence (needs SALib: the bands extra)")
    validate.add_argument("--samples", type=int, default=64, help="band samples (default 64)")
    validate.add_argument("--seed", type=seed_number, default=0, help="the hypercube's seed")
    validate.add_argument("--force", action="store_true",
                          help="delete band archives of other samples or inputs instead of "
                               "moving them aside")
    executor_options(validate, "run the bands")
    absorbed_power_option(validate)


def cmd_validate(args):
    from .. import validate
    bar = progress_bar(args, unit="step", desc="validate")

    def told(text):
        if bar is not None:
            bar.set_postfix_str(text, refresh=False)
            bar.update()

    if args.bands and not 8 <= args.samples <= 10_000:
        raise InputError(f"--samples must lie in 8 .. 10000 (the influence ranking needs 8), "
                         f"got {args.samples}")
    if args.bands:
        from ..bands import salib
        salib()                                   # missing SALib: say so before any work
        executor = make_executor(args)
    try:
        report = validate.run(args.out, str(Path(args.out).with_suffix(".md")),
                              predictions=not args.no_predictions, progress=told,
                              absorbed_power=args.absorbed_power)
    finally:
        if bar is not None:
            bar.close()
    if args.bands:
        report["bands"] = _bands(args, executor, report)
    if args.json:
        print(to_json(report))
        return
    print(validate.markdown(report["rows"], report["predictions"],
                            report["model_ii_comparison"]))
    if args.bands:
        from ..bands import markdown
        print(markdown(report["bands"]))
        print(f"band figure: {report['bands']['figure']}")
    print(f"archive: {report['archive']}; report: {report['report']}")


def _bands(args, executor, report) -> dict:
    """`validate --bands`: the bands of validate's conditions and of every disclosed frequency
    table (validate.frequency_sets), into the archive, the report and a figure beside them."""
    from .. import validate
    from ..bands import FORMS, SEEDS, markdown, run_bands
    from ..io import write_report
    from ..plot import band_chart
    folder = Path(args.out).parent
    bar = StudyProgress(args)
    try:
        bands = run_bands(validate.band_conditions(), args.samples, args.seed, executor,
                          args.workers, folder, progress=bar,
                          frequency_sets=validate.frequency_sets(),
                          forms=FORMS, seeds=SEEDS, other="delete" if args.force else "aside")
    finally:
        bar.close()
    text = markdown(bands)
    write_report(args.out, "bands", bands, text)
    with open(report["report"], "a") as handle:
        handle.write(text)
    bands["figure"] = str(band_chart(bands, Path(args.out).with_name(
        Path(args.out).stem + "_bands.png")))
    return bands
