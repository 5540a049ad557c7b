"""`python -m sim.train`: train the deep VOI estimator on a dataset of `python -m sim.dataset`.

Seeded and reproducible on the CPU; early stopping on the validation regret; the checkpoint (written
only once finished) carries the network's config and where and how it was trained.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from planning.errors import ModelError
from planning.learned.data import DatasetError, combine, load_dataset
from planning.learned.encoding import ENCODINGS
from planning.learned.model import load_checkpoint, save_checkpoint
from planning.learned.network import FORMULATIONS
from planning.learned.training import (
    CLASS_EDGES,
    OPTIMISERS,
    REWARD_LOSSES,
    Trainer,
    TrainingDiverged,
    TrainSettings,
)
from world.cli import Parser, UsageError, check_seeds, error, note
from world.files import OutputError, PendingFile
from world.stopping import command, interrupted_status, until_stopped


def build_parser() -> argparse.ArgumentParser:
    p = Parser(prog="python -m sim.train", description=__doc__)
    p.add_argument(
        "--data",
        type=Path,
        nargs="+",
        required=True,
        help="dataset file(s) (.npz) from python -m sim.dataset",
    )
    p.add_argument("--formulation", choices=FORMULATIONS, default="regression", help="(default regression)")
    p.add_argument("--depth", type=int, default=None, help="label depth: 1 or the dataset's (default)")
    p.add_argument("--optimiser", choices=OPTIMISERS, default="adam", help="sgd: the paper's baseline")
    p.add_argument("--lr", type=float, default=None, help="learning rate (default 0.01 SGD, 0.001 Adam)")
    p.add_argument("--batch", type=int, default=None, help="beliefs per batch (default 10 SGD, 32 Adam)")
    p.add_argument("--epochs", type=int, default=30, help="epochs at most (default 30)")
    p.add_argument("--patience", type=int, default=4, help="epochs without a better validation regret")
    p.add_argument(
        "--fraction", type=float, default=1.0, help="share of the training data used (default 1.0)"
    )
    p.add_argument("--validation", type=float, default=0.15, help="share of episodes for validation")
    p.add_argument("--test", type=float, default=0.15, help="share of episodes held out for testing")
    p.add_argument("--encoding", choices=ENCODINGS, default="max", help="belief image scaling (default max)")
    p.add_argument("--hidden", type=int, default=64, help="hidden units per fully connected layer")
    p.add_argument(
        "--labels",
        choices=("entropy", "decision"),
        default="entropy",
        help="entropy: the exact VOI of the dataset's depth (default); decision: its decision VOI "
        "(sim.dataset --labels decision), with the cop's reach as a second input channel",
    )
    p.add_argument(
        "--label-temperature",
        type=float,
        help="policy only: 0 for the best question as the label (default), else soft labels "
        "softmax(VOI / (t x unit))",
    )
    p.add_argument(
        "--class-edges",
        choices=CLASS_EDGES,
        help="reward only: the 62 classes' edges, top (k/62)^2 (square, the default) or the training "
        "labels' quantiles",
    )
    p.add_argument(
        "--reward-loss",
        choices=REWARD_LOSSES,
        help="reward only: the class likelihood (nll, the paper's; default) or a two-hot target",
    )
    p.add_argument(
        "--voi-top", type=float, help="reward only: the top class edge in nats (default depth ln 2)"
    )
    p.add_argument(
        "--rank-weight", type=float, help="not policy: weight of a listwise ranking term (default 0)"
    )
    p.add_argument("--seed", type=int, default=0, help="seeds the split, the weights and the batches")
    p.add_argument("--init", type=Path, help="a checkpoint of the same network to start from (fine-tuning)")
    p.add_argument("--out", type=Path, required=True, help="the checkpoint to write (.pt)")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    return p


# the options that belong to some formulations only: given with another, they would change nothing
ONLY_FOR = {
    "--label-temperature": ("label_temperature", ("policy",)),
    "--class-edges": ("class_edges", ("reward",)),
    "--reward-loss": ("reward_loss", ("reward",)),
    "--voi-top": ("voi_top", ("reward",)),
    "--rank-weight": ("rank_weight", tuple(f for f in FORMULATIONS if f != "policy")),
}


def _formulation_options(args: argparse.Namespace) -> dict:
    """The formulation's own options as given (UsageError for one of another formulation)."""
    given = {}
    for flag, (name, formulations) in ONLY_FOR.items():
        value = getattr(args, name)
        if value is None:
            continue
        if args.formulation not in formulations:
            raise UsageError(
                f"{flag} belongs to --formulation {' or '.join(formulations)}, not {args.formulation}"
            )
        given[name] = value
    return given


def settings_from(args: argparse.Namespace) -> TrainSettings:
    if args.out.suffix != ".pt" or not (args.out.parent if str(args.out.parent) else Path(".")).is_dir():
        raise UsageError(f"--out {args.out} must be a .pt file in an existing folder")
    options = _formulation_options(args)
    temperature = options.get("label_temperature", 0.0)
    if not (math.isfinite(temperature) and temperature >= 0.0):
        raise UsageError(f"--label-temperature must be non-negative, got {temperature}")
    check_seeds("--seed", args.seed)
    try:
        return TrainSettings(
            formulation=args.formulation,
            depth=args.depth,
            optimiser=args.optimiser,
            learning_rate=args.lr,
            batch_size=args.batch,
            max_epochs=args.epochs,
            patience=args.patience,
            fraction=args.fraction,
            validation=args.validation,
            test=args.test,
            hidden=args.hidden,
            encoding=args.encoding,
            labels=args.labels,
            seed=args.seed,
            **options,
        )
    except ValueError as err:
        raise UsageError(str(err)) from None


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    return until_stopped(parser.prog, lambda: _main(parser, argv), "no checkpoint written")


def _main(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    try:
        args = parser.parse_args(argv)
        settings = settings_from(args)
        names = [str(p) for p in args.data]
        dataset = combine([load_dataset(p) for p in args.data], names)
        init = None if args.init is None else load_checkpoint(args.init)
        trainer = Trainer(dataset, settings, init)
        out = PendingFile(args.out)  # an unusable --out fails now, not after the training
    except (UsageError, DatasetError, ModelError, ValueError, OutputError) as err:
        error(parser.prog, err)
        return 2
    try:
        return _train(args, trainer, names, out)
    except KeyboardInterrupt as err:
        note(parser.prog, "interrupted; no checkpoint written")
        return interrupted_status(err)
    except (OutputError, TrainingDiverged) as err:  # a full disk: the old checkpoint, if any, is as it was
        error(parser.prog, err)
        return 1
    finally:
        out.discard()


def _train(args: argparse.Namespace, trainer: Trainer, names: list[str], out: PendingFile) -> int:
    """Fit, test and write the checkpoint into `out`."""
    from tqdm import tqdm

    settings = trainer.settings

    progress = not args.quiet and sys.stderr.isatty()
    with tqdm(total=settings.max_epochs, unit="epoch", disable=not progress, dynamic_ncols=True) as bar:

        def on_epoch(record: dict[str, float]) -> None:
            bar.set_postfix(loss=f"{record['loss']:.4f}", top1=f"{record['top1_agreement']:.3f}")
            bar.update(1)

        summary = trainer.fit(on_epoch)
    test = trainer.test()
    model = trainer.model({**summary, "test": test}, " ".join(names))
    out.commit(lambda f: save_checkpoint(f, model))
    if not args.quiet:
        keys = ("epoch", "epochs_run", "loss", "top1_agreement", "top3_agreement", "regret", "train_s")
        report = {"out": str(args.out), **{k: summary[k] for k in keys}, "test": test}
        print(json.dumps(finite(report), allow_nan=False))  # JSON has no NaN: a figure not had is null
    return 0


def finite(value: object) -> object:
    """`value` with every float that is not a finite number (NaN, infinity) replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite(v) for v in value]
    return value


if __name__ == "__main__":
    sys.exit(command(main))
