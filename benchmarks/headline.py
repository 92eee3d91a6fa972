"""The two headline runs of m113a1-B MODEL III (default wheel and track, warm cache), timed the way
`ridsim bench` times them, through nothing but `pipeline.prepare` and `pipeline.run`, so that the
same script measures an older commit installed beside this one (not a test: figures only):

    git worktree add ../base REV && (cd ../base && python -m venv .venv && .venv/bin/pip install -e .)
    ../base/.venv/bin/python benchmarks/headline.py > base.json
    .venv/bin/python benchmarks/headline.py > now.json

Prints one JSON object: per run the walls (s), their median and the seat peak, seat rms, pitch
rms and absorbed power.
"""
import json
import statistics

from ridsim_sym import pipeline

RUNS = [("obstacle-6in", "half-round-6in", 14.3, 2.5, 3), ("lete48", "lete48", 13.5, 20.0, 1)]


def main():
    report = {}
    for name, course, speed, t_end, repeats in RUNS:
        case = pipeline.prepare("m113a1-B", course, model="III", speed_kmh=speed)
        pipeline.run(case, min(t_end, 1.0))          # warm: compile, integrator set-up
        walls = []
        for _ in range(repeats):
            result, _, _, metrics = pipeline.run(case, t_end)
            walls.append(result.wall_s)
        report[name] = {"walls_s": walls, "median_s": statistics.median(walls),
                        "metrics": {key: metrics[key] for key in
                                    ("seat_peak_g", "seat_rms_g", "pitch_rms_rad_s2",
                                     "absorbed_power_w")}}
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
