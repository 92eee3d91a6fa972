"""`control design`: an LQR gain for a vehicle's active actuators, on its exact linearisation
(ridsim_sym/control.py); a MODEL's `control = { gain = FILE }` closes the loop with it."""
from __future__ import annotations

import numpy as np

from .options import overrides, to_json, vehicle_options


def add(sub):
    control = sub.add_parser("control", help="controllers for active actuators: `control "
                                             "design` writes an LQR gain file")
    actions = control.add_subparsers(dest="action", required=True, metavar="{design}")
    design = actions.add_parser("design", help="an LQR gain on the vehicle's exact "
                                               "linearisation (Bryson's rule on seat "
                                               "acceleration, suspension travel, actuator "
                                               "force)")
    vehicle_options(design)
    design.add_argument("--out", dest="gain", required=True, metavar="GAIN",
                        help="the gain file to write: .toml (text), .npz or .mat")
    design.add_argument("--seat-acc", type=float, default=1.0,
                        help="acceptable seat vertical acceleration, m/s^2 (default 1)")
    design.add_argument("--travel", type=float, default=0.05,
                        help="acceptable suspension travel at each actuator, m (default 0.05)")
    design.add_argument("--actuator", type=float, default=None,
                        help="acceptable actuator force and demand, N (default: the smallest "
                             "force limit)")
    design.add_argument("--force", action="store_true", help="replace an existing GAIN file")


def cmd_control(args):
    from .. import pipeline
    from ..control import check_gain_target, design_lqr, write_gain
    check_gain_target(args.gain, args.force)            # before the build
    case = pipeline.prepare(args.vehicle, "flat", args.model, args.wheel, args.track,
                            overrides=overrides(args.set), compile_c=False)
    gain = design_lqr(case, args.seat_acc, args.travel, args.actuator)
    provenance = {"command": "ridsim control design", "vehicle": str(args.vehicle),
                  "model": case.vehicle.spec["model"], "set": list(args.set)}
    write_gain(gain, args.gain, args.force, provenance)
    slowest = lambda poles: float(np.max(poles.real))
    report = {"gain": str(args.gain), "actuators": gain["actuators"], "states": gain["states"],
              "weights": gain["weights"],
              "open_loop_slowest_pole": slowest(gain["open_loop_poles"]),
              "closed_loop_slowest_pole": slowest(gain["closed_loop_poles"]),
              "K_max": float(np.abs(gain["K"]).max())}
    if args.json:
        print(to_json(report))
        return
    print(f"{args.gain}: LQR gain for {', '.join(gain['actuators'])} on {len(gain['states'])} "
          f"states; slowest pole {report['open_loop_slowest_pole']:.3g} 1/s open loop, "
          f"{report['closed_loop_slowest_pole']:.3g} 1/s closed")
