"""python -m grasp_client: evaluate a batch, predict one condition, plot, check health.

  python -m grasp_client [--address HOST:PORT] evaluate BATCH.json [--format table|json|csv] [--plot OUT.png]
                         [--allow-partial]
  python -m grasp_client predict CONDITION.json [--format table|json|csv] [--plot OUT.png]
  python -m grasp_client focus-map BATCH.json OUT.png [--condition N]
  python -m grasp_client csv-to-json BATCH.csv OUT.json [--options OPTIONS.json]
  python -m grasp_client health
The address also comes from GRASP_ADDRESS. Exit codes: 0 ok, 1 the call failed, 2 usage,
3 unreadable input, 4 some conditions of a batch failed (the others' results are printed;
--allow-partial exits 0 then), as grasp-client's. --format csv prints grasp-client's CSV
(docs/output-formats.md); --json is --format json.
"""
import argparse
import json
import os
import sys

EXIT_SOME_CONDITIONS_FAILED = 4  # as grasp-client's

from . import plots
from .batch import batch_from_csv, load_batch, load_condition, to_json
from .client import GraspClient, GraspError
from .output_formats import json_with_defaults
from .results import format_warnings


def _add_format(command):
    command.add_argument("--format", choices=("table", "json", "csv"),
                         help="table (the default), json (proto3 JSON, every field) or csv (a row per "
                              "condition, units in the column names; docs/output-formats.md)")
    command.add_argument("--json", action="store_true", help="--format json")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m grasp_client", description=__doc__.split("\n")[0])
    parser.add_argument("--address", default=os.environ.get("GRASP_ADDRESS", "127.0.0.1:50051"))
    parser.add_argument("--deadline", type=float, default=60.0, help="seconds per call")
    parser.add_argument("--chunk-size", type=int, default=1000)
    parser.add_argument("--in-flight", type=int, default=4)
    sub = parser.add_subparsers(dest="command", required=True)
    ev = sub.add_parser("evaluate", help="evaluate a batch file (proto3 JSON)")
    ev.add_argument("batch")
    _add_format(ev)
    ev.add_argument("--plot", help="write a panel per condition to this PNG or SVG")
    ev.add_argument("--allow-partial", action="store_true",
                    help=f"exit 0 when some conditions failed (else exit {EXIT_SOME_CONDITIONS_FAILED})")
    pr = sub.add_parser("predict", help="predict one condition (a PredictGraspRequest in JSON)")
    pr.add_argument("condition")
    _add_format(pr)
    pr.add_argument("--plot", help="write the forces and force triangle to this PNG or SVG")
    fm = sub.add_parser("focus-map", help="plot the valid-focus map of one condition of a batch")
    fm.add_argument("batch")
    fm.add_argument("out")
    fm.add_argument("--condition", type=int, default=0, help="index of the condition")
    cj = sub.add_parser("csv-to-json", help="convert a CSV batch to proto3 JSON")
    cj.add_argument("csv")
    cj.add_argument("out")
    cj.add_argument("--options", help="a JSON file of BatchOptions")
    sub.add_parser("health", help="grpc.health.v1 Check")
    args = parser.parse_args(argv)
    if hasattr(args, "format"):  # evaluate, predict: --json is --format json
        if args.json and args.format not in (None, "json"):
            parser.error(f"--json is --format json; it conflicts with --format {args.format}")
        args.format = "json" if args.json else args.format or "table"

    try:
        if args.command == "csv-to-json":
            options = None
            if args.options:
                with open(args.options, encoding="utf-8") as f:
                    options = json.load(f)
            request = batch_from_csv(args.csv, options)
            with open(args.out, "w", encoding="utf-8") as f:
                f.write(to_json(request) + "\n")
            print(f"wrote {args.out} ({len(request.conditions)} conditions)")
            return 0
        request = None
        if args.command in ("evaluate", "focus-map"):
            request = load_batch(args.batch)
        elif args.command == "predict":
            request = load_condition(args.condition)
    except (OSError, ValueError) as e:
        print(f"grasp_client: {e}", file=sys.stderr)
        return 3

    try:
        client = GraspClient(args.address, deadline_s=args.deadline, chunk_size=args.chunk_size,
                             max_in_flight=args.in_flight)
    except ValueError as e:  # a malformed address
        print(f"grasp_client: --address (or GRASP_ADDRESS): {e}", file=sys.stderr)
        return 2
    try:
        if args.command == "health":
            serving = client.health()
            print("SERVING" if serving else "NOT_SERVING")
            return 0 if serving else 1
        if args.command == "evaluate":
            result = client.evaluate(request)
            if args.format == "csv":
                result.to_csv(sys.stdout)
            else:
                print(json_with_defaults(result.response) if args.format == "json" else result.summary_table())
            if args.plot:
                plots.save(plots.batch_overview(request, result), args.plot)
            if result.failed_count and not args.allow_partial:
                print(f"grasp_client: {result.failed_count} of {len(result.results)} conditions failed "
                      f"(exit {EXIT_SOME_CONDITIONS_FAILED}; --allow-partial exits 0)", file=sys.stderr)
                return EXIT_SOME_CONDITIONS_FAILED
            return 0
        if args.command == "predict":
            prediction = client.predict(request)
            if args.format == "csv":
                prediction.to_csv(sys.stdout)
            elif args.format == "json":
                print(json_with_defaults(prediction.message))
            else:
                for name, F, c in zip(("thumb", "index", "middle"), prediction.forces, prediction.constraints):
                    print(f"{name:<7} force ({F[0]:7.3f}, {F[1]:7.3f}, {F[2]:7.3f}) N   push "
                          f"{'yes' if c['unilateral_holds'] else 'NO'}   cone {'yes' if c['friction_holds'] else 'NO'}")
                print(f"grip force {prediction.grip_force:.4f} N   cost {prediction.cost:.6f} N m   "
                      f"stable {'yes' if prediction.stable else 'no'}   solver {prediction.solver_status}")
                for line in format_warnings(prediction):
                    print(line)
            if args.plot:
                plots.save(plots.prediction_figure(request.condition.contacts, prediction), args.plot)
            return 0
        if args.command == "focus-map":
            if not 0 <= args.condition < len(request.conditions):
                print(f"grasp_client: --condition must lie in 0..{len(request.conditions) - 1}", file=sys.stderr)
                return 2
            contacts = request.conditions[args.condition].condition.contacts
            fig, ax = plots.plt.subplots(figsize=(5, 5))
            plots.plot_valid_focus_map(ax, client.valid_focus_map(contacts), contacts,
                                       title=request.conditions[args.condition].id)
            plots.save(fig, args.out)
            return 0
    except GraspError as e:
        print(f"grasp_client: {e}", file=sys.stderr)
        for field, description in e.violations[:20]:
            print(f"  {field}: {description}", file=sys.stderr)
        return 1
    except ValueError as e:
        print(f"grasp_client: {e}", file=sys.stderr)
        return 2
    finally:
        client.close()
    return 2


if __name__ == "__main__":
    sys.exit(main())
