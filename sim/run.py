"""`python -m sim.run --scene fleming`: run one search episode; summary, metrics, video and plots."""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from estimation.guards import PROFILES
from planning.errors import ModelError
from planning.problems.capture import PlanSettings
from planning.registry import CHECKPOINTS, SCHEDULERS, registered, scheduler_label, spec
from sim.environments.by_scenario import Environment, open_episode
from sim.environments.scenarios import PRIORS, SCENARIOS, Scenario, scenario, scenario_names
from sim.environments.settings import MAX_VOI_DEPTH, MOVES, QUESTION_SETS, EpisodeSettings
from sim.environments.task import EpisodeResult, StepRecord
from sim.person import cli as live
from world import names
from world.cli import Parser, UsageError, error, note
from world.errors import RenderingError, SceneError
from world.files import OutputError, PendingFile, exists, is_folder, json_writer
from world.stopping import Stops, command

if TYPE_CHECKING:
    from sim.outputs.plots import PlotFolder
    from sim.outputs.recording import Recorder
    from sim.outputs.video import VideoWriter

DEFAULT_SCENARIO = "fleming"
DEFAULT_FPS = 4.0


def learns_guard(args: argparse.Namespace) -> bool:
    """Whether the filter learns the guard's reliability: as --learn-guard / --no-learn-guard say,
    else with a person (who is not the model guard the filter assumes) and not with the simulated one."""
    return args.human != "simulated" if args.learn_guard is None else bool(args.learn_guard)


def _whole_number(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text}")
    return value


def _any_number(text: str) -> float:
    """A float as written (nan and inf included), for settings that check their own range."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _plan_settings(args: argparse.Namespace) -> PlanSettings:
    """The plan scheduler's search limits: a budget, a simulation count, or both (a count alone
    makes the search deterministic)."""
    budget = args.plan_budget
    if budget is None and args.plan_simulations is None:
        budget = PlanSettings().budget_s
    return PlanSettings(budget_s=budget, simulations=args.plan_simulations)


def _positive_int(text: str) -> int:
    value = _whole_number(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number of at least 1, got {value}")
    return value


def _seed(text: str) -> int:
    value = _whole_number(text)
    if not 0 <= value < 2**63:
        raise argparse.ArgumentTypeError(f"expected a seed between 0 and 2**63 - 1, got {value}")
    return value


COST_HELP = (
    "cost of a question in its VOI's units: seconds of search saved for decision and cnn-decision, "
    "nats for exact and cnn (default 0)"
)


def _cost(text: str) -> float:
    value = _number(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"expected a non-negative cost, got {text}")
    return value


def _fps(text: str) -> float:
    value = _number(text)
    if not 0.5 <= value <= 60:
        raise argparse.ArgumentTypeError(f"expected frames per second between 0.5 and 60, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = Parser(
        prog="python -m sim.run",
        description="A cop robot searches the scene for a robber robot, asking a simulated human the "
        "question of highest value of information every few steps.",
    )
    p.add_argument(
        "--scene",
        default=DEFAULT_SCENARIO,
        help=f"scene name (known: {', '.join(scenario_names())}) or the path of an MJCF file that follows "
        f"the scene conventions (default {DEFAULT_SCENARIO})",
    )
    p.add_argument("--steps", type=_positive_int, default=400, help="decision steps at most (default 400)")
    p.add_argument("--seed", type=_seed, default=0, help="seed of the whole run (default 0)")
    default_scheduler = SCENARIOS[DEFAULT_SCENARIO].scheduler
    p.add_argument(
        "--scheduler",
        help=f"who picks the questions: {', '.join(sorted(SCHEDULERS))} (default: the scene's, "
        f"{default_scheduler} for {DEFAULT_SCENARIO})",
    )
    default_horizon = SCENARIOS[DEFAULT_SCENARIO].horizon
    p.add_argument(
        "--horizon",
        type=_positive_int,
        default=None,
        help=f"look-ahead depth T of VOI, 1-{MAX_VOI_DEPTH} (default: the scene's, {default_horizon} for "
        f"{DEFAULT_SCENARIO})",
    )
    p.add_argument(
        "--model",
        type=Path,
        help="checkpoint of the cnn or cnn-decision scheduler, policy file of the amdp scheduler, or "
        "opening book of the opening scheduler (default: the scene's shipped one, for the horizon)",
    )
    _add_questions_option(p)
    p.add_argument(
        "--question-period",
        type=_positive_int,
        default=None,
        help="ask every n_q steps (default: the scene's, 5 for fleming, 1 for gridworld)",
    )
    p.add_argument("--question-cost", type=_cost, default=None, help=COST_HELP)
    p.add_argument(
        "--prior",
        choices=PRIORS,
        help="belief over the robber's start, also where it starts (default: the scene's mixture if it "
        "has one, else uniform)",
    )
    _add_plan_options(p)
    _add_guard_options(p)
    p.add_argument("--video", type=Path, help="write an H.264 MP4 of the run here")
    p.add_argument("--fps", type=_fps, default=None, help="--video: frames per second (default 4)")
    p.add_argument("--metrics", type=Path, help="write the metrics JSON here")
    p.add_argument("--plots", type=Path, help="write PNG plots into this folder")
    p.add_argument("--continue-after-capture", action="store_true", help="keep searching after the capture")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    live.add_options(p)
    return p


def _add_questions_option(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--questions",
        choices=QUESTION_SETS,
        help="the scene's question set: paper (the 16 the paper asked) or testbed (the 68 of the testbed: "
        "5 relations of each landmark, 3 of each room) (default: the scene's, testbed in fleming; a "
        "network scheduler's default is the set its checkpoint was trained on)",
    )
    p.add_argument(
        "--moves",
        choices=tuple(MOVES),
        help="how the cop drives: steady (0.45 m/s, 0.15 m/s at a right-angle turn) or swift (0.5 m/s, "
        "0.25 m/s at a turn) (default: the scene's)",
    )


def _add_plan_options(p: argparse.ArgumentParser) -> None:
    """The plan scheduler's search limits (README, "Moves and questions planned together")."""
    p.add_argument(
        "--plan-budget",
        type=_any_number,
        default=None,
        help="the plan scheduler's wall time per decision in seconds (default 0.5; with "
        "--plan-simulations alone, none: a deterministic search)",
    )
    p.add_argument(
        "--plan-simulations",
        type=_whole_number,
        default=None,
        help="the plan scheduler's simulations per decision (default: as many as the budget allows)",
    )


def _add_guard_options(p: argparse.ArgumentParser) -> None:
    """The simulated guard's profile and the filter that learns how far to trust it."""
    profiles = "; ".join(
        f"{g.name} ({g.description}: P(yes | true) {g.hit_rate:g}, P(yes | false) {g.false_alarm_rate:g})"
        for g in PROFILES.values()
    )
    p.add_argument(
        "--guard",
        default="model",
        metavar="PROFILE",
        help=f"how the simulated guard answers (default model): {profiles}".replace("%", "%%"),
    )
    p.add_argument(
        "--learn-guard",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the filter learns the guard's reliability with the robber's position, and the scheduler "
        "values questions with it (default: on with a person, --human terminal or web, who is not the "
        "model guard; off for the simulated guard, whose answers the filter's human model describes; "
        "what the learning costs the model guard: docs/guards.md)",
    )


def _check_output_file(path: Path | None, what: str, suffix: str) -> None:
    if path is None:
        return
    if path.suffix.lower() != suffix:
        raise UsageError(f"{what} {path} must end in {suffix}")
    if is_folder(path):
        raise UsageError(f"{what} {path} is a folder")
    parent = path.parent if str(path.parent) else Path(".")
    if not is_folder(parent):
        raise UsageError(f"{what} {path}: folder {parent} does not exist")


def _check_collisions(args: argparse.Namespace) -> None:
    """UsageError when two outputs would be one file (or a file a plot goes into), before the run."""
    from sim.outputs.plots import PLOT_NAMES

    def where(path: Path) -> Path:
        return Path(os.path.abspath(path))

    named = (("--video", args.video), ("--metrics", args.metrics))  # their suffixes differ
    files = [(flag, where(path)) for flag, path in named if path is not None]
    if args.plots is None:
        return
    folder = where(args.plots)
    for flag, path in files:
        if path == folder or path in folder.parents:
            raise UsageError(f"{flag} {path} and the --plots folder {args.plots} are one path")
        if path.parent == folder and path.name in PLOT_NAMES:
            raise UsageError(f"{flag} {path} is one of the plots --plots writes")


def _check_applicable(args: argparse.Namespace) -> None:
    """UsageError for an option the run would ignore (as for --port without the web page): the plan
    scheduler's limits with another scheduler, a question cost or a horizon with a scheduler that
    weighs none, --fps without a video."""
    name = args.scheduler or scenario(args.scene).scheduler
    plan = (("--plan-budget", args.plan_budget), ("--plan-simulations", args.plan_simulations))
    for flag, value in plan:
        if value is not None and name != "plan":
            raise UsageError(f"{flag} limits the plan scheduler's search; --scheduler {name} makes none")
    if args.question_cost is not None and not spec(name).cost:
        weighs = ", ".join(registered(cost=True))
        raise UsageError(f"--question-cost is weighed by the schedulers {weighs}; {name} weighs no cost")
    if args.horizon is not None and not spec(name).horizon:
        ahead = ", ".join(n for n, s in SCHEDULERS.items() if s.horizon)
        raise UsageError(f"--horizon is the look-ahead of the schedulers {ahead}; {name} looks at none")
    if args.fps is not None and args.video is None:
        raise UsageError("--fps is the frame rate of --video, and no --video is written")


def settings_from(args: argparse.Namespace) -> EpisodeSettings:
    if args.scene not in scenario_names() and not args.scene.lower().endswith(".xml"):
        raise UsageError(f"unknown scene {args.scene!r}; known scenes: {', '.join(scenario_names())}")
    if args.scheduler is not None and args.scheduler not in SCHEDULERS:
        raise UsageError(f"unknown scheduler {args.scheduler!r}; known: {', '.join(sorted(SCHEDULERS))}")
    if args.horizon is not None and args.horizon > MAX_VOI_DEPTH:
        limit = SCENARIOS[args.scene].max_horizon if args.scene in SCENARIOS else MAX_VOI_DEPTH
        raise UsageError(f"--horizon of {args.scene!r} must be between 1 and {limit}, got {args.horizon}")
    _check_applicable(args)
    if args.questions is not None and args.scene in SCENARIOS and SCENARIOS[args.scene].kind != "search":
        raise UsageError(
            f"--questions {args.questions} is a search scene's question set; {args.scene!r} asks none"
        )
    _check_output_file(args.video, "--video", ".mp4")
    _check_output_file(args.metrics, "--metrics", ".json")
    if args.plots is not None and exists(args.plots) and not is_folder(args.plots):
        raise UsageError(f"--plots {args.plots} exists and is not a folder")
    _check_collisions(args)
    live.guard_settings(args)
    if args.guard not in PROFILES:
        raise UsageError(f"unknown --guard {args.guard!r}; known: {', '.join(PROFILES)}")
    if args.guard != "model" and args.human != "simulated":
        raise UsageError(
            f"--guard is the simulated guard's profile; with --human {args.human} a person answers"
        )
    try:
        return EpisodeSettings(
            steps=args.steps,
            scheduler=args.scheduler,
            voi_depth=args.horizon,
            model=None if args.model is None else str(args.model),
            question_period=args.question_period,
            question_cost=args.question_cost or 0.0,
            prior=args.prior,
            questions=args.questions,
            moves=args.moves,
            continue_after_capture=args.continue_after_capture,
            plan=_plan_settings(args),
            guard=args.guard,
            learn_guard=learns_guard(args),
        )
    except ValueError as err:
        raise UsageError(str(err)) from None


def summary(result: EpisodeResult, tracking: bool = False) -> str:
    """The one-line summary; `tracking`: a scenario with nothing to capture (the grid world)."""
    n = max(1, len(result.entropy))
    caught = f"captured at step {result.capture_step}" if result.captured else "not captured"
    if tracking:
        caught = "tracking"
    entropy = sum(result.entropy) / n
    error = sum(result.map_error_m) / n
    label = scheduler_label(result.scheduler, result.voi_depth)
    return (
        f"{result.scene} seed {result.seed} scheduler {label}: {caught}; "
        f"{result.steps} steps, {len(result.questions)} questions, mean entropy {entropy:.3f} nats, "
        f"mean MAP error {error:.2f} m, {result.steps_per_s:.1f} steps/s"
    )


def build_episode(args: argparse.Namespace, settings: EpisodeSettings) -> Environment:
    """The episode of the command line's scenario, its renderer tried once; a scene that cannot be
    loaded, or a MuJoCo that cannot render here, is a usage error."""
    from sim.outputs.recording import OVERHEAD_SIZE

    try:
        chosen: Scenario = scenario(args.scene)
        if args.model is not None and spec(settings.scheduler or chosen.scheduler).checkpoint is None:
            readers = sum((registered(checkpoint=kind) for kind in CHECKPOINTS), ())
            raise UsageError(
                f"--model is the checkpoint, policy or book file of a scheduler that reads one; it needs "
                f"--scheduler {', '.join(readers[:-1])} or {readers[-1]}"
            )
        if chosen.kind != "search" and (args.guard != "model" or args.learn_guard):  # given, not default
            raise UsageError(f"--guard and --learn-guard need a search scenario, not {chosen.name!r}")
        if chosen.kind != "search" and args.moves is not None:
            raise UsageError(f"--moves is how the cop drives; scenario {chosen.name!r} has no cop")
        web = args.human == "web"  # the web page's supervisor view needs the overhead render
        overhead = OVERHEAD_SIZE if args.video is not None or web else None
        episode = open_episode(chosen, settings, overhead_size=overhead)
    except (SceneError, ModelError, RenderingError, ValueError) as err:
        raise UsageError(str(err)) from None
    probe = names.COP_CAMERA if chosen.kind == "search" else names.OVERHEAD_CAMERA
    try:
        episode.world.render(probe, *settings.camera_size)
    except RenderingError as err:
        episode.close()
        raise UsageError(str(err)) from None
    return episode


@dataclass
class Outputs:
    """The run's output files, their temporary files already created (so an unusable path fails
    before the run) and replaced only by finished ones."""

    video: VideoWriter | None = None
    metrics: PendingFile | None = None
    plots: PlotFolder | None = None

    @classmethod
    def reserve(cls, args: argparse.Namespace) -> Outputs:
        """Create each output's temporary file; UsageError naming the path that cannot be written."""
        from sim.outputs.plots import PlotFolder
        from sim.outputs.video import VideoWriter

        out = cls()
        try:
            if args.metrics is not None:
                out.metrics = PendingFile(args.metrics)
            if args.video is not None:
                out.video = VideoWriter(args.video, fps=args.fps or DEFAULT_FPS)
            if args.plots is not None:
                out.plots = PlotFolder(args.plots)
        except OutputError as err:
            out.discard()
            raise UsageError(str(err)) from None
        return out

    def discard(self) -> None:
        """Write nothing more: every temporary file not yet moved into place is removed."""
        if self.video is not None:
            self.video.abort()
        if self.metrics is not None:
            self.metrics.discard()
        if self.plots is not None:
            self.plots.discard()


def run(args: argparse.Namespace, stops: Stops) -> int:
    settings = settings_from(args)
    outputs = Outputs.reserve(args)
    try:
        episode = build_episode(args, settings)
        try:
            return _run_episode(args, episode, outputs, stops)
        finally:
            stops.write_phase()
            episode.close()
    finally:
        stops.write_phase()
        outputs.discard()  # what was not finished (nothing, after a whole run)


def _run_episode(args: argparse.Namespace, episode: Environment, outputs: Outputs, stop: Stops) -> int:
    """Run the episode, then write the metrics, the video and the plots, in that order (the small
    and sure first). A fault during the run (a video that cannot be written) stops it and writes
    nothing; one while writing leaves the files before it written. Either is one line and exit
    status 1. A stop signal (Ctrl-C, SIGTERM, SIGHUP): see world.stopping.Stops; the exit status is
    then 128 + its number."""
    from tqdm import tqdm

    from sim.outputs.recording import FrameContext, Recorder, answer_word

    show_progress = not args.quiet and sys.stderr.isatty() and args.human != "terminal"
    bar = tqdm(total=episode.settings.steps, unit="step", disable=not show_progress, dynamic_ncols=True)
    recorder = Recorder(FrameContext.of(episode), video=outputs.video, plots=outputs.plots)

    def on_step(record: StepRecord) -> None:
        recorder.add(record)
        bar.update(1)
        if record.question is not None:
            bar.set_postfix_str(f"asked: {record.question.question} -> {answer_word(record.question)}")

    extra: dict = {}
    try:
        if args.human == "simulated":
            result = episode.run(args.seed, on_step, stop=stop)
        else:
            result, extra = live.run_with_person(args, episode, on_step, stop)
    except KeyboardInterrupt:  # a second signal: leave now, still finishing the files
        try:
            result = episode.result()
        except (RuntimeError, AttributeError):  # not even reset: nothing ran, nothing to write
            raise KeyboardInterrupt from None
    except OutputError as err:
        raise RunFault(str(err)) from None
    finally:
        stop.write_phase()
        bar.close()
    failures = _write_outputs(outputs, recorder, result, extra, stop)
    interrupted = stop.requested
    if not args.quiet:
        tracking = episode.scenario.kind == "gridworld"
        print(summary(result, tracking) + (" (interrupted)" if interrupted else ""))
    if failures:
        raise RunFault("; ".join(failures), stop.status if interrupted else 1)
    return stop.status if interrupted else 0


def _write_outputs(
    outputs: Outputs, recorder: Recorder, result: EpisodeResult, extra: dict, stop: Stops
) -> list[str]:
    """The metrics, the video (a second signal now drops it, the old file kept), then the plots; what
    could not be written, in one line each."""
    failures = []
    if outputs.metrics is not None:
        try:
            outputs.metrics.commit(json_writer(result.metrics() | extra))
        except OutputError as err:
            failures.append(str(err))
    try:
        stop.cuttable(recorder.close)
    except OutputError as err:
        failures.append(str(err))
    except KeyboardInterrupt:
        recorder.abort_video()
        failures.append(f"the video {outputs.video.path if outputs.video else ''} was dropped: interrupted")
    try:
        recorder.finish(result)
    except OutputError as err:
        failures.append(str(err))
    return failures


class RunFault(Exception):
    """A fault during or after the run (a full disk, a failed encoder): one line, a non-zero exit
    status that is not 2, and no file half-written."""

    def __init__(self, message: str, status: int = 1) -> None:
        super().__init__(message)
        self.status = status


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    with Stops(graceful=True) as stops:
        try:
            return _main(parser, argv, stops)
        except KeyboardInterrupt:
            note(parser.prog, "interrupted; no file was half-written")
            return stops.status


def _main(parser: argparse.ArgumentParser, argv: Sequence[str] | None, stops: Stops) -> int:
    try:
        args = parser.parse_args(argv)
        return run(args, stops)
    except UsageError as err:
        error(parser.prog, err)
        return 2
    except RenderingError as err:
        error(parser.prog, err)
        return 2
    except RunFault as err:
        error(parser.prog, err)
        return err.status


if __name__ == "__main__":
    sys.exit(command(main))
