"""The ``lunarsweep`` command line (``python -m planner`` is the same program).

Subcommands are verbs; each has one ``_add_<verb>`` function that declares its
arguments and one ``_cmd_<verb>(args) -> int`` that runs it. :func:`main`
turns deliberate errors into exit codes: :class:`InputError` (bad input) → 2
with its lines on stderr, any other :class:`LunarsweepError` (e.g. a plan that
cannot be made) → 1 with a one-line message on stderr. Results go to stdout,
progress and errors to stderr.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from control.errors import InputError, LunarsweepError

EXIT_OK = 0
EXIT_FAILED = 1  # the input was fine but the job could not be done
EXIT_BAD_INPUT = 2


def _print(text: str, stream=None) -> None:
    """Print, falling back to ASCII where the terminal cannot encode a character (e.g. ``m²``)."""
    stream = stream or sys.stdout
    try:
        print(text, file=stream)
    except UnicodeEncodeError:
        print(text.replace("²", "^2").encode("ascii", "replace").decode("ascii"), file=stream)


# --------------------------------------------------------------------------- validate


def _add_validate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "validate",
        help="check scenario files against the format and report problems",
        description="Check scenario files (spec/scenario.md). Prints 'ok: NAME (N panels, face area A m²)' "
        "per valid file; for an invalid file prints every problem as FILE:LINE: KEY.PATH: message on "
        "stderr. Exit 0 when all files are valid, 2 otherwise.",
        epilog="example: lunarsweep validate scenarios/*.yaml",
    )
    p.add_argument(
        "files",
        nargs="+",
        metavar="FILE",
        help="scenario YAML file(s), e.g. scenarios/vsat_pair.yaml",
    )
    p.set_defaults(func=_cmd_validate)


def _cmd_validate(args: argparse.Namespace) -> int:
    from planner.scenario import load_scenario  # imported here: keeps `--help` fast

    status = EXIT_OK
    for file in args.files:
        try:
            scenario = load_scenario(file)
        except InputError as exc:
            _print(str(exc), sys.stderr)
            status = EXIT_BAD_INPUT
            continue
        _print(f"ok: {scenario.name} ({len(scenario.panels)} panels, face area {scenario.face_area:.2f} m²)")
    return status


# --------------------------------------------------------------------------- plan


def _add_plan(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan",
        help="choose stances, sweep strokes and drives for a scenario; write DIR/plan.json and DIR/plan.png",
        description="Plan a cleaning mission (spec/plan.md): coverage strokes, reachable stances (minimum "
        "set cover), the stance tour and the OMPL drive legs. Writes DIR/plan.json (atomically), "
        "DIR/plan.png (map) "
        "and DIR/scenario.yaml (a byte copy of the scenario, for `simulate`). Exit 0 when a plan was written "
        "(even with uncovered parts, listed in the plan and on stderr), 1 when no plan can be made, 2 on bad "
        "input.",
        epilog="example: lunarsweep plan scenarios/vsat_pair.yaml -o out/",
    )
    p.add_argument("scenario", metavar="SCENARIO", help="scenario YAML file, e.g. scenarios/vsat_pair.yaml")
    p.add_argument(
        "-o",
        "--out",
        default="out",
        metavar="DIR",
        help="output directory, created if missing (default: out), e.g. -o out/vsat",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=0,
        help="seed of every random choice (default 0): same scenario and seed, same plan; e.g. --seed 3",
    )
    p.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help="processes for the stages that split by panel, stance or leg (default: the usable CPUs, at "
        "most 4; 1 plans in one process); the plan does not depend on it, e.g. --workers 2",
    )
    p.set_defaults(func=_cmd_plan)


def _workers(text: str) -> int:
    """``--workers``: a whole number of at least 1 (argparse reports anything else, exit 2)."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number of at least 1, got {text!r}")
    return n


def _cmd_plan(args: argparse.Namespace) -> int:
    from planner.plan import plan_command

    return plan_command(args.scenario, args.out, seed=args.seed, workers=args.workers)


# --------------------------------------------------------------------------- simulate, demo, campaign


def _add_simulate(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="execute a plan end to end in MuJoCo; write metrics.json, log.npz, force.png, coverage.png",
        description="Simulate a plan (spec/plan.md) on the MuJoCo plant under the scenario gravity, with the "
        "whole-body QP controller and the force admittance / tangential loops reading only the simulated "
        "sensors. The scenario is read from scenario.yaml next to the plan (written by `lunarsweep plan`) "
        "unless --scenario is given; its SHA-256 must match the plan's. Exit 0 when the mission ran, 1 when "
        "the simulation failed, 2 on bad input.",
        epilog="example: lunarsweep simulate out/plan.json -o out/",
    )
    p.add_argument("plan", metavar="PLAN", help="plan file written by `lunarsweep plan`, e.g. out/plan.json")
    p.add_argument(
        "-o",
        "--out",
        default=None,
        metavar="DIR",
        help="output directory (default: the plan's directory), e.g. -o out/sim",
    )
    p.add_argument(
        "--scenario",
        default=None,
        metavar="FILE",
        help="scenario file the plan was made from (default: scenario.yaml beside the plan), "
        "e.g. --scenario scenarios/vsat_pair.yaml",
    )
    p.add_argument("--seed", type=int, default=0, help="sensor-noise seed (default 0), e.g. --seed 7")
    p.add_argument(
        "--max-strokes",
        type=int,
        default=None,
        metavar="N",
        help="simulate only the first N strokes (default: all), e.g. --max-strokes 2",
    )
    p.set_defaults(func=_cmd_simulate)


def _cmd_simulate(args: argparse.Namespace) -> int:
    from pathlib import Path

    from sim.commands import simulate_command

    out = args.out if args.out is not None else str(Path(args.plan).parent)
    return simulate_command(
        args.plan, out, scenario_path=args.scenario, seed=args.seed, max_strokes=args.max_strokes
    )


def _add_demo(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "demo",
        help="plan and simulate the default scenario and say where the outputs are",
        description="Plan and simulate the default scenario (well under two minutes) and print where the "
        "plan, map, metrics and force plots are.",
        epilog="example: lunarsweep demo -o out/demo",
    )
    p.add_argument(
        "-o",
        "--out",
        default="out/demo",
        metavar="DIR",
        help="output directory (default: out/demo), e.g. -o /tmp/demo",
    )
    p.set_defaults(func=_cmd_demo)


def _cmd_demo(args: argparse.Namespace) -> int:
    from sim.commands import demo_command

    return demo_command(args.out)


def _add_campaign(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campaign",
        help="run N seeded simulations of a plan with perturbed plant parameters; summarise the outcomes",
        description="Monte Carlo campaign: N simulations of the plan, each with plant parameters drawn from "
        "the campaign (a campaign file, or the default one), reproducible from the campaign seed and the run "
        "index. Runs go to a local process pool, or to a Ray cluster with --ray. Results stream to "
        "DIR/runs.jsonl; --resume finishes only the missing runs; DIR/summary.json and DIR/summary.png at "
        "the end.",
        epilog="example: lunarsweep campaign out/plan.json --runs 32 -o out/campaign",
    )
    p.add_argument("plan", metavar="PLAN", help="plan file written by `lunarsweep plan`, e.g. out/plan.json")
    p.add_argument(
        "-o",
        "--out",
        default="out/campaign",
        metavar="DIR",
        help="output directory (default: out/campaign), e.g. -o out/mc",
    )
    p.add_argument(
        "--runs",
        type=int,
        default=None,
        metavar="N",
        help="number of runs (default: the campaign file's, 64 for the built-in one), e.g. --runs 16",
    )
    p.add_argument(
        "--campaign",
        default=None,
        metavar="FILE",
        help="campaign file (lunarsweep.campaign/1 YAML) naming what varies and how; default: the "
        "built-in campaign, e.g. --campaign my_campaign.yaml",
    )
    p.add_argument(
        "--seed", type=int, default=None, help="campaign seed (overrides the file's), e.g. --seed 11"
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="K",
        help="local pool size (default: CPU count), e.g. --workers 2",
    )
    p.add_argument(
        "--ray",
        default=None,
        metavar="ADDRESS",
        help="run on a Ray cluster at ADDRESS, or start one with 'local' (needs the ray extra: "
        "pip install 'lunarsweep[ray]'), e.g. --ray local",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="keep the runs already in DIR/runs.jsonl and run only the missing ones, e.g. --resume",
    )
    p.add_argument(
        "--scenario",
        default=None,
        metavar="FILE",
        help="scenario the plan was made from (default: scenario.yaml beside the plan), "
        "e.g. --scenario scenarios/benchtop.yaml",
    )
    p.add_argument(
        "--max-strokes",
        type=int,
        default=None,
        metavar="N",
        help="simulate only the first N strokes of each run (default: all), e.g. --max-strokes 1",
    )
    p.add_argument(
        "--keep-runs",
        action="store_true",
        help="keep each run's simulator outputs in DIR/runs/IIII/ (log, plots); the minimum stability margin "
        "is then taken from the logged wheel loads when the simulator does not report it, e.g. --keep-runs",
    )
    p.set_defaults(func=_cmd_campaign)


def _cmd_campaign(args: argparse.Namespace) -> int:
    from sim.campaign import campaign_command

    return campaign_command(
        args.plan,
        args.out,
        runs=args.runs,
        campaign_file=args.campaign,
        seed=args.seed,
        workers=args.workers,
        ray_address=args.ray,
        resume=args.resume,
        scenario_path=args.scenario,
        max_strokes=args.max_strokes,
        keep_runs=args.keep_runs,
    )


# --------------------------------------------------------------------------- parser and main

#: one entry per subcommand, in the order ``--help`` lists them. Add new verbs here.
SUBCOMMANDS: list[Callable[[argparse._SubParsersAction], None]] = [
    _add_validate,
    _add_plan,
    _add_simulate,
    _add_demo,
    _add_campaign,
]


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand."""
    from planner import __version__

    parser = argparse.ArgumentParser(
        prog="lunarsweep",
        description="Plan and simulate the cleaning of lunar solar-array fields by a long-reach boom rover.",
        epilog="example: lunarsweep validate scenarios/vsat_pair.yaml",
    )
    parser.add_argument(
        "--version",
        action="version",
        version=f"lunarsweep {__version__}",
        help="print the version and exit, e.g. lunarsweep --version",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for add in SUBCOMMANDS:
        add(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the program; returns the exit code (0 ok, 1 could not be done, 2 bad input).

    Args:
        argv: arguments without the program name; ``None`` reads ``sys.argv[1:]``.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if not argv:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) or a usage error (2)
        code = exc.code
        return code if isinstance(code, int) else (EXIT_OK if code is None else EXIT_BAD_INPUT)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except InputError as exc:
        _print(str(exc), sys.stderr)
        return EXIT_BAD_INPUT
    except LunarsweepError as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        _print(f"lunarsweep {args.command}: error: {message}", sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        _print("lunarsweep: interrupted", sys.stderr)
        return 130
