"""``python -m rotor_sim dataset SPEC --out DIR``: a labelled corpus of offline bags.

``--jobs N`` runs the items on N local processes; ``--scheduler tcp://HOST:PORT`` submits the
same tasks to a Dask ``distributed`` cluster.  See :mod:`rotor_sim.dataset`.
"""

from __future__ import annotations

import argparse
import logging
import os

from .cli_args import file_access, positive_int
from .errors import Interrupted
from .progress import ProgressBar
from .stop import StopRequest

log = logging.getLogger("rotor_sim")


def _seed(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seed must be a whole number, got {text!r}") from None


def register(subparsers) -> None:
    """Add the ``dataset`` sub-command to ``subparsers``."""
    p = subparsers.add_parser(
        "dataset",
        help="a labelled corpus: many scenario bags drawn from a spec, with a manifest",
    )
    p.add_argument("spec", metavar="SPEC", help="corpus spec YAML, or a shipped one (baseline)")
    p.add_argument("--out", required=True, metavar="DIR", help="corpus directory (resumable)")
    p.add_argument(
        "--jobs",
        type=positive_int("--jobs"),
        help=f"local worker processes (default: all cores, {os.cpu_count() or 1} here)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a Dask distributed scheduler, tcp://HOST:PORT: run the items on its workers",
    )
    p.add_argument("--seed", type=_seed, help="use this seed instead of the spec's")
    p.set_defaults(func=cmd_dataset)


def cmd_dataset(args: argparse.Namespace) -> int:
    """``dataset``: generate (or finish) the corpus of ``args.spec`` in ``args.out``."""
    from .dataset import DatasetError, check_seed, generate, load_spec, resolve_spec

    if args.scheduler and args.jobs is not None:
        raise DatasetError(
            "--jobs is for local processes; with --scheduler the cluster's workers run the items"
        )
    if args.seed is not None:
        check_seed(args.seed, "--seed")
    with file_access(args.spec):
        spec = load_spec(resolve_spec(args.spec))
    jobs = args.jobs or os.cpu_count() or 1
    if not args.verbose:  # one line per scenario event of hundreds of items is noise here
        logging.getLogger("rotor_sim.schedule").setLevel(logging.WARNING)
    bar = ProgressBar("corpus")

    def progress(done: int, total: int, sim_done: float, sim_total: float, frac: float) -> None:
        bar.label = (
            f"corpus {done}/{total} items, {sim_done / 60:.1f}/{sim_total / 60:.1f} sim min"
        )
        bar(frac)

    # SIGINT/SIGTERM only ask for a stop, looked at between batches and while waiting for
    # workers: a signal never cuts a bag, the manifest or the pool's shutdown half-way
    stop = StopRequest().install()
    try:
        with file_access(args.out):
            corpus = generate(
                spec,
                args.out,
                seed=args.seed,
                jobs=jobs,
                scheduler=args.scheduler,
                progress=progress,
                stop=stop,
            )
    except Interrupted as exc:
        raise Interrupted(
            exc.signum,
            f"{exc}; the finished items stay in {args.out} (manifest complete: false); run "
            "the same command again to finish the corpus",
        ) from None
    finally:
        bar.close()
        stop.restore()
    rate = corpus.simulated_s / corpus.wall_s if corpus.wall_s > 0 else 0.0
    log.info(
        "%s: %d items (%d made, %d already there), %.1f simulated min made in %.1f s (%.0fx "
        "real time); manifest %s",
        args.out,
        len(corpus.items),
        corpus.made,
        corpus.skipped,
        corpus.simulated_s / 60,
        corpus.wall_s,
        rate,
        corpus.out / "manifest.json",
    )
    return 0
