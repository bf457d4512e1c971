"""``python -m rotor_sim``: the offline command line.

Sub-commands: ``simulate``, ``labels``, ``analyze``, ``paper``, ``stability`` and ``bag`` (this
module), and one module per larger command (:data:`COMMAND_MODULES`, each with a
``register(subparsers)`` that adds its parser and sets its ``func``).  Errors the user can fix
are one line on stderr and exit code 2, with no traceback and no output file.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from pathlib import Path
from typing import Sequence

from .cases import resolve_run
from .cli_args import (
    Parser,
    UsageError,
    add_overrides,
    file_access,
    overrides,
    positive_float,
)
from .errors import Interrupted, ParameterError, RotorSimError, SimulationError
from .params import BearingModel
from .output import write_text
from .progress import ProgressBar
from .stop import StopRequest

log = logging.getLogger("rotor_sim")

#: Modules of this package that add a sub-command: ``register(subparsers)`` in each.
COMMAND_MODULES: tuple[str, ...] = (
    "dataset_command",
    "plots_command",
    "score_command",
    "runup_command",
)

#: With no --sample-rate, output every step but at most this many samples per simulated second.
DEFAULT_MAX_SAMPLE_RATE = 2000.0

EXIT_USAGE = 2
EXIT_SIMULATION = 3


def build_parser() -> argparse.ArgumentParser:
    """The ``python -m rotor_sim`` parser: simulate, analyze, paper, stability, bag info/repair."""
    parser = Parser(prog="python -m rotor_sim", description="rotor_sim offline tools")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)

    sim = sub.add_parser(
        "simulate",
        help="integrate a case of Table 1 and write the trajectory, or play a scenario into a bag",
    )
    sim.add_argument("--case", type=int, help="Table 1 case, 1-5 (required without --scenario)")
    sim.add_argument(
        "--scenario",
        help=(
            "scenario name (config/scenarios) or YAML path: write the rig's messages (probes, "
            "shaft, /clock, truth) to the bag directory --out, as the live simulator publishes "
            "them"
        ),
    )
    sim.add_argument(
        "--namespace", default="/", help="with --scenario: the simulator's namespace (default /)"
    )
    sim.add_argument("--bearing", default="uncavitated", help="uncavitated (default) or cavitated")
    sim.add_argument(
        "--duration",
        type=positive_float("--duration"),
        help="simulated time, s (default: the Table's)",
    )
    sim.add_argument(
        "--dt", type=positive_float("--dt"), help="RK4 step, s (default: the Table's)"
    )
    sim.add_argument(
        "--sample-rate",
        type=positive_float("--sample-rate"),
        help=(
            "output rate, Hz; a whole number of steps (default: every step, at most "
            f"{DEFAULT_MAX_SAMPLE_RATE:g} Hz)"
        ),
    )
    add_overrides(sim)
    sim.add_argument(
        "--out",
        required=True,
        metavar="FILE.npz|FILE.csv|BAG_DIR",
        help="output file; with --scenario a new bag directory",
    )
    sim.set_defaults(func=cmd_simulate)

    lb = sub.add_parser(
        "labels", help="label intervals (start, end, label, source) of a bag's ground truth (CSV)"
    )
    lb.add_argument("bag", help="bag directory or .mcap file recorded with the truth topics")
    lb.add_argument("--out", help="write the CSV here instead of stdout")
    lb.set_defaults(func=cmd_labels)

    an = sub.add_parser(
        "analyze", help="spectra, 1X/2X vectors and whirl state of a recorded signal (JSON report)"
    )
    an.add_argument(
        "file", help=".npz from simulate, .npz with t, x, y, phase and speed, or a bag"
    )
    an.add_argument(
        "--window",
        type=positive_float("--window"),
        default=1.0,
        help="window length, s (default 1)",
    )
    an.add_argument(
        "--update-rate",
        type=positive_float("--update-rate"),
        default=1.0,
        help="reports per second of signal, Hz (default 1)",
    )
    an.add_argument(
        "--start", type=float, default=0.0, help="report windows ending after this time, s"
    )
    an.add_argument(
        "--natural-frequency",
        type=positive_float("--natural-frequency"),
        help="rotor natural frequency, Hz (default: from the file's parameters)",
    )
    an.add_argument(
        "--clearance",
        type=positive_float("--clearance"),
        help="radial clearance, m (default: from the file)",
    )
    an.add_argument(
        "--speed",
        type=positive_float("--speed"),
        help="running speed, Hz (default: from the keyphasor phase)",
    )
    an.add_argument("--summary", action="store_true", help="leave the per-window features out")
    an.add_argument("--out", help="write the JSON report here instead of stdout")
    an.set_defaults(func=cmd_analyze)

    pp = sub.add_parser(
        "paper",
        help="reproduce Simulations 1-5 of the seed paper: figures, report.md, results.json",
    )
    pp.add_argument("--out", required=True, help="output directory")
    pp.add_argument(
        "--duration",
        type=positive_float("--duration"),
        help="simulated time of every run, s (default: the Table's)",
    )
    pp.add_argument("--jobs", type=int, help="worker processes (default: all cores)")
    pp.add_argument("--no-convergence", action="store_true", help="skip the half-step repeats")
    pp.add_argument(
        "--no-readings",
        action="store_true",
        help="skip the readings matrix (only the literal runs and their half-step repeats)",
    )
    pp.set_defaults(func=cmd_paper)

    sb = sub.add_parser(
        "stability",
        help="linearised film coefficients, eigenvalues and threshold speed vs speed (JSON)",
    )
    sb.add_argument("--case", type=int, required=True, help="Table 1 case, 1-5")
    sb.add_argument("--bearing", default="cavitated", help="cavitated (default) or uncavitated")
    sb.add_argument(
        "--speeds",
        metavar="A:B:STEP",
        help="speeds to analyse, Hz (default: 60 from 1/10 to 3 times the Table's speed)",
    )
    add_overrides(sb)
    sb.add_argument("--no-plots", action="store_true", help="write stability.json only")
    sb.add_argument("--out", required=True, metavar="DIR", help="output directory")
    sb.set_defaults(func=cmd_stability)

    bg = sub.add_parser("bag", help="inspect or repair a rosbag2 MCAP bag")
    bsub = bg.add_subparsers(dest="bag_command", required=True, parser_class=Parser)
    bi = bsub.add_parser("info", help="topics, counts, duration and probe-stream gaps (JSON)")
    bi.add_argument("bag", help="bag directory or .mcap file")
    bi.set_defaults(func=cmd_bag_info)
    br = bsub.add_parser(
        "repair",
        help="copy every readable message of a bag cut mid-write into a new, complete bag",
    )
    br.add_argument("bag", help="bag directory or .mcap file")
    br.add_argument("--out", help="new bag directory (default: BAG-repaired); never overwritten")
    br.set_defaults(func=cmd_bag_repair)
    for name in COMMAND_MODULES:
        importlib.import_module(f"{__package__}.{name}").register(sub)
    return parser


def cmd_paper(args: argparse.Namespace) -> int:
    """``paper``: reproduce Simulations 1-5 into ``--out`` (report.md, results.json, figures)."""
    import time
    from pathlib import Path

    from .paper import reproduce

    start = time.monotonic()
    tty = sys.stderr.isatty()

    def progress(i: int, n: int, what: str) -> None:
        line = f"[{i}/{n}] {what}, {time.monotonic() - start:.0f} s"
        print(
            ("\r" + line.ljust(70)) if tty else line,
            end="" if tty and i < n else "\n",
            file=sys.stderr,
            flush=True,
        )

    res = reproduce(
        Path(args.out),
        duration=args.duration,
        jobs=args.jobs,
        with_convergence=not args.no_convergence,
        with_readings=not args.no_readings,
        progress=progress,
    )
    print(
        f"wrote {args.out}/report.md, results.json and figures; {res.wall_time_s:.1f} s",
        file=sys.stderr,
    )
    return 0


def cmd_stability(args: argparse.Namespace) -> int:
    """``stability``: linear stability sweep of a case into ``--out`` (JSON and figures)."""
    import json

    from .report import clean_json
    from .stability import default_speeds, parse_speeds, sweep
    from .stability_plots import plot_sweep

    values = overrides(args)
    speeds = parse_speeds(args.speeds) if args.speeds else None
    cfg = resolve_run(args.case, args.bearing, values)
    result = sweep(cfg.params, cfg.bearing, speeds or default_speeds(cfg.params), case=cfg.case)
    text = json.dumps(clean_json(result.to_json()), indent=1, allow_nan=False)
    out = Path(args.out)
    with file_access(args.out):
        out.mkdir(parents=True, exist_ok=True)
        write_text(out / "stability.json", text + "\n")
        if not args.no_plots:
            plot_sweep(result, out)
    th = result.threshold
    if th is not None and th.speed is not None:
        log.info("threshold %.6g Hz, whirl ratio %.4f", th.speed, th.whirl_ratio)
    elif th is not None and th.unstable_from_start:
        log.info("unstable already at %g Hz", result.coefficients[0].equilibrium.speed)
    else:
        log.info("stable over the whole speed range")
    log.info("wrote %s", out / "stability.json")
    return 0


def cmd_bag_info(args: argparse.Namespace) -> int:
    """Print the bag's summary and integrity report; exit 1 when the bag is not intact."""
    import json

    from . import bag
    from .report import clean_json

    with file_access(args.bag):
        rep = bag.info(args.bag)
    print(json.dumps(clean_json(rep), indent=1, allow_nan=False, default=str))
    if not rep["integrity"]["ok"]:
        print(
            f"bag info: {args.bag} is damaged: "
            + "; ".join(rep["integrity"]["problems"][:5])
            + f"; 'python -m rotor_sim bag repair {args.bag}' copies what is readable",
            file=sys.stderr,
        )
        return 1
    return 0


def cmd_bag_repair(args: argparse.Namespace) -> int:
    """``bag repair``: copy a damaged bag's readable messages into a new bag; print the result."""
    import json
    from pathlib import Path

    from . import bag

    src = Path(args.bag)
    out = Path(args.out) if args.out else bag.default_repair_path(src)
    with file_access(args.bag):
        result = bag.repair(src, out)
    print(json.dumps(result, indent=1))
    return 0


def cmd_analyze(args: argparse.Namespace) -> int:
    """``analyze``: condition-monitoring analysis of an ``.npz`` or a bag, as JSON."""
    import json

    from .analysis import AnalysisConfig
    from .report import analyze, load_signals

    cfg = AnalysisConfig(
        window=args.window,
        update_rate=args.update_rate,
        natural_frequency=args.natural_frequency,
        clearance=args.clearance,
        speed=args.speed,
    )
    cfg.validate()
    with file_access(args.file):
        signals = load_signals(args.file)
    report = analyze(signals, cfg, start=args.start)
    if args.summary:
        for plane in report["planes"].values():
            plane.pop("windows")
    text = json.dumps(report, indent=1, allow_nan=False)
    if args.out:
        with file_access(args.out):
            write_text(args.out, text + "\n")
    else:
        print(text)
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    """``simulate``: integrate one case of Table 1; write the samples to ``.npz`` or ``.csv``.

    On journal contact the samples before it are written and the exit code is
    ``EXIT_SIMULATION``.
    """
    from .output import COLUMN_UNITS, write_samples
    from .simulation import run, steps_per_sample

    if args.scenario:
        return _simulate_scenario(args)
    if args.case is None:
        raise ParameterError("--case", "required (or give --scenario)")
    if args.out and not args.out.lower().endswith((".npz", ".csv")):
        raise ParameterError("--out", f"unknown file type for {args.out!r}; use .npz or .csv")
    BearingModel.parse(args.bearing)
    values = overrides(args)
    cfg = resolve_run(args.case, args.bearing, values, dt=args.dt, duration=args.duration)
    stride = steps_per_sample(cfg.dt, args.sample_rate, DEFAULT_MAX_SAMPLE_RATE)
    n_steps = int(round(cfg.duration / cfg.dt))
    log.info(
        "case %s %s: %d RK4 steps of %g s, a sample every %d steps",
        cfg.case,
        cfg.bearing.value,
        n_steps,
        cfg.dt,
        stride,
    )
    bar = ProgressBar(f"case {cfg.case} {cfg.bearing.value}")
    try:
        samples = run(cfg.params, cfg.bearing, cfg.dt, cfg.duration, stride=stride, progress=bar)
    finally:
        bar.close()
    meta = cfg.metadata()
    meta.update(
        sample_rate=1.0 / (stride * cfg.dt),
        steps_per_sample=stride,
        status="ok" if samples.error is None else "stopped",
        columns_units=COLUMN_UNITS,
    )
    if samples.error is not None:
        meta["error"] = {
            "message": str(samples.error),
            "time": samples.error.time,
            "eccentricity": samples.error.eccentricity,
        }
    path = write_samples(args.out, samples, meta)
    if samples.error is not None:
        print(
            f"rotor_sim simulate: error: {samples.error}; wrote the {len(samples)} samples before "
            f"it to {path}",
            file=sys.stderr,
        )
        return EXIT_SIMULATION
    log.info("wrote %d samples to %s", len(samples), path)
    return 0


def _simulate_scenario(args: argparse.Namespace) -> int:
    """``simulate --scenario``: the live simulator's stream, written offline to a bag."""
    from .rig_bag import write_bag
    from .scenario import load as load_scenario
    from .simulator_config import SimulatorConfig, scenario_values

    sc = load_scenario(args.scenario)
    if args.case is not None and args.case != sc.case:
        raise ParameterError("--case", f"scenario {sc.name} runs case {sc.case}; leave --case out")
    if args.out.lower().endswith((".npz", ".csv")):
        raise ParameterError("--out", "with --scenario the output is a bag directory")
    values = {**scenario_values(sc), **overrides(args)}
    for name, value in (("dt", args.dt), ("sample_rate", args.sample_rate)):
        if value is not None:
            values[name] = value
    if args.duration is not None:
        values["duration"] = args.duration
    cfg = SimulatorConfig.from_flat(sc.case, sc.bearing, values, None, sc)
    bar = ProgressBar(f"scenario {sc.name}")
    stop = StopRequest().install()  # a signal asks; the bag is finished between two batches

    def progress(frac: float) -> None:
        bar(frac)
        stop.check()

    try:
        path, counts = write_bag(cfg, args.out, args.namespace, progress=progress)
    except Interrupted as exc:
        raise Interrupted(
            exc.signum, f"{exc}; the bag {args.out} is finished with the blocks made so far"
        ) from None
    finally:
        bar.close()
        stop.restore()
    log.info("wrote %d messages to %s", sum(counts.values()), path)
    return 0


def cmd_labels(args: argparse.Namespace) -> int:
    """``labels``: the label intervals of a bag's ground truth as CSV."""
    from .labels import read_labels, to_csv

    with file_access(args.bag):
        text = to_csv(read_labels(args.bag))
    if args.out:
        with file_access(args.out):
            write_text(args.out, text)
    else:
        sys.stdout.write(text)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); return the exit code.

    ``EXIT_USAGE`` for a usage, parameter or input error, ``EXIT_SIMULATION`` when
    the journal hits the wall, 130 on Ctrl-C; every error is one line on stderr.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(f"{exc}", file=sys.stderr)
        return EXIT_USAGE
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(name)s: %(message)s",
        stream=sys.stderr,
    )
    try:
        return int(args.func(args) or 0)
    except ParameterError as exc:
        print(f"rotor_sim {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except SimulationError as exc:
        print(f"rotor_sim {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_SIMULATION
    except Interrupted as exc:  # a stop signal, taken at a safe point: 128 + its number
        print(f"rotor_sim {args.command}: {exc}", file=sys.stderr)
        return 128 + exc.signum
    except RotorSimError as exc:
        print(f"rotor_sim {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"rotor_sim {args.command}: interrupted", file=sys.stderr)
        return 130


def console_main() -> None:
    """Console-script wrapper (``ros2 run rotor_sim rotor_sim simulate ...``)."""
    code = main()
    # the work is done: a late Ctrl-C while the interpreter shuts down changes nothing
    StopRequest().ignore_from_now()
    sys.exit(code)
