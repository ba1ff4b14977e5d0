"""``python -m pendulum_dqn``: the command line.

Bad input ends with exit status 2 and one line naming the flag, before anything is
written.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

from ..agent.config import (
    ENGINES,
    FIELD_CHOICES,
    FIELD_TYPES,
    VARIANTS,
    DQNConfig,
    field_docs,
    variant_config,
)
from ..baselines.results import DEFAULT_RESOLUTIONS
from ..training.executor import SCHEDULER_VARIABLE
from .progress import progress_bar
from .study_definition import FULL


class CommandLineError(Exception):
    """A bad flag: printed as one line, exit status 2."""


class OneLineParser(argparse.ArgumentParser):
    """argparse, but an error is one line without the usage block."""

    def error(self, message):
        raise CommandLineError(message)


def add_config_flags(parser: argparse.ArgumentParser) -> None:
    """One flag per DQNConfig field (``--learning-rate`` and ``--learning_rate``), help from its docstring."""
    docs = field_docs(DQNConfig)
    group = parser.add_argument_group("hyperparameters (defaults: the course report's Table I; see agent/config.py)")
    for field in dataclasses.fields(DQNConfig):
        flags = [f"--{field.name.replace('_', '-')}"]
        if "_" in field.name:
            flags.append(f"--{field.name}")
        if field.name == "learning_rate":
            flags.append("--lr")
        kind = FIELD_TYPES[field.type]
        text = f"{docs.get(field.name, '')} Default: {field.default}.".replace("%", "%%")
        if kind is bool:  # --double-q / --no-double-q
            group.add_argument(*flags, dest=field.name, action=argparse.BooleanOptionalAction, default=None,
                               help=text)
        else:
            group.add_argument(*flags, dest=field.name, type=kind, default=None, choices=FIELD_CHOICES.get(field.name),
                               metavar=kind.__name__.upper() if field.name not in FIELD_CHOICES else None, help=text)


def parse_variants(text: str) -> list[str]:
    if text == "all":
        return list(VARIANTS)
    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in VARIANTS]
    if unknown or not names:
        raise CommandLineError(f"argument --variants: unknown variant {', '.join(unknown) or repr(text)}; "
                               f"choose 'all' or a comma-separated list of {', '.join(VARIANTS)}")
    return list(dict.fromkeys(names))


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid int value: {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


COMMANDS = {
    "train": ("train DQN runs of any variants and seeds as one batch",
              "Train every (variant, seed) pair, shared out over worker processes; write one file per "
              "run and DIR/manifest.json."),
    "baselines": ("tabular Q-learning and the optimal controller",
                  "Train tabular Q-learning over seeds and solve the known model by value iteration; "
                  "write the study folder DIR/q-learning/ (a run file per seed, as train writes) and "
                  "DIR/optimal.npz."),
    "design": ("phase 2's design power, from phase 1's runs in a build",
               "Print the power of every test of phase 2's plan (analysis/phase2_plan.py) at the "
               "plan's seeds, and the seeds each would need for power 0.8, simulated from phase 1's "
               "runs in BUILD (a full reproduce's), and what the plan costs in multiply-adds. Trains "
               "nothing."),
    "sweep": ("a grid of config values x variants x seeds",
              "Train every variant and seed at every cell of the grid that the --set lists span; "
              "cached and resumable; DIR/manifest.json lists each run with the overrides the grid "
              "set."),
    "reproduce": ("the whole study: runs, baselines, notebooks, PDF",
                  "Train what is missing (runs are cached by a hash of config, seed and code), run "
                  "the baselines, execute every notebook with papermill and build the PDF."),
}
"""Each subcommand's one-line help and its description, in the order ``--help`` lists them."""


def subcommand(commands, name: str) -> OneLineParser:
    """The parser of subcommand ``name``, with its help and description from :data:`COMMANDS`."""
    help_text, description = COMMANDS[name]
    return commands.add_parser(name, help=help_text, description=description)


def build_parser() -> OneLineParser:
    """The command line: one subcommand each, added by its own function below."""
    parser = OneLineParser(prog="python -m pendulum_dqn", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    for add in (add_train, add_baselines, add_design, add_sweep, add_reproduce):
        add(commands)
    return parser


def add_train(commands) -> None:
    """``train``: DQN runs of any variants and seeds as one batch."""
    train = subcommand(commands, "train")
    train.add_argument("--variants", default="all",
                       help=f"'all' or a comma-separated list of: {', '.join(VARIANTS)}. Default: all.")
    train.add_argument("--seeds", type=positive_int, default=FULL.seeds, metavar="N",
                       help=f"train seeds 0..N-1 of each variant. Default: {FULL.seeds}, the study's.")
    train.add_argument("--out", type=Path, required=True, metavar="DIR",
                       help="folder for the run files and manifest.json")
    add_executor_flags(train)
    train.add_argument("--threads", type=positive_int, default=1, metavar="N",
                       help="torch intra-op threads per worker, for the torch engine (the native kernel is "
                            "single-threaded); recorded in the manifest. Default: 1.")
    train.add_argument("--engine", choices=("auto", *ENGINES), default=None,
                       help="'native': the compiled CPU kernel; 'torch': batched tensors, on the CPU or CUDA "
                            "(their float32 rounding differs); 'auto' (the default): native on the CPU where "
                            "the kernel supports the config, else torch, saying why.")
    train.add_argument("--force", action="store_true", help="replace a study already in DIR")
    add_config_flags(train)


def add_baselines(commands) -> None:
    """``baselines``: tabular Q-learning and the optimal controller."""
    baselines = subcommand(commands, "baselines")
    baselines.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder for the baseline files")
    baselines.add_argument("--seeds", type=positive_int, default=FULL.seeds, metavar="N",
                           help=f"Q-learning seeds 0..N-1, the DQN runs' seeds. Default: {FULL.seeds}.")
    baselines.add_argument("--step-size", type=float, default=0.1, metavar="ALPHA",
                           help="Q-learning step size α in (0, 1]. Default: 0.1.")
    baselines.add_argument("--resolutions", default=",".join(map(str, DEFAULT_RESOLUTIONS)), metavar="N,N,...",
                           help="value-iteration grid sizes (nodes per axis), coarse to fine. "
                                f"Default: {','.join(map(str, DEFAULT_RESOLUTIONS))}.")
    baselines.add_argument("--quiet", action="store_true", help="no progress bar")
    add_config_flags(baselines)


def add_design(commands) -> None:
    """``design``: phase 2's design power from a build's phase-1 runs."""
    design = subcommand(commands, "design")
    design.add_argument("--build", type=Path, default=Path("build"), metavar="BUILD",
                        help="a build folder holding runs/, gap/ and confirmation/. Default: build.")


def add_sweep(commands) -> None:
    """``sweep``: a grid of config values × variants × seeds."""
    sweep = subcommand(commands, "sweep")
    sweep.add_argument("--set", dest="settings", action="append", default=[], metavar="FIELD=V1,V2,...",
                       help="a config field and the values to sweep it over (repeatable; any field of train's "
                            "hyperparameters, e.g. learning_rate=3e-5,1e-4)")
    sweep.add_argument("--variants", default="standard",
                       help=f"'all' or a comma-separated list of: {', '.join(VARIANTS)}. Default: standard.")
    sweep.add_argument("--seeds", type=positive_int, default=5, metavar="N", help="seeds 0..N-1. Default: 5.")
    sweep.add_argument("--episodes", type=positive_int, default=DQNConfig.episodes, metavar="N",
                       help=f"episodes of every run. Default: {DQNConfig.episodes}.")
    sweep.add_argument("--out", type=Path, required=True, metavar="DIR", help="the sweep's folder")
    sweep.add_argument("--report", action="store_true",
                       help="then run notebooks/08_sweep.py on it into DIR/notebook and DIR/figures")
    add_executor_flags(sweep)


def add_reproduce(commands) -> None:
    """``reproduce``: the whole study."""
    reproduce = subcommand(commands, "reproduce")
    reproduce.add_argument("--build", type=Path, default=Path("build"), metavar="DIR",
                           help="build folder. Default: build (build/smoke with --smoke).")
    reproduce.add_argument("--smoke", action="store_true", help="the same pipeline at a tiny budget, for CI")
    reproduce.add_argument("--extend", action="store_true",
                           help="also train the extension (exploratory: collapsed runs continued and two cells at "
                                "twice the episodes), which the report then includes")
    add_executor_flags(reproduce)

def add_executor_flags(command: argparse.ArgumentParser) -> None:
    """Where the runs train (--workers, --scheduler) and whether their progress is shown (--quiet)."""
    command.add_argument("--workers", type=positive_int, default=os.cpu_count() or 1, metavar="N",
                         help="worker processes of the embedded Dask cluster (one single-threaded worker each); "
                              "results do not depend on it. Default: one per core.")
    command.add_argument("--scheduler", default=None, metavar="ADDRESS",
                         help="train on the Dask cluster of this scheduler (tcp://host:8786, or tls:// with Dask's "
                              f"security settings) and start nothing here. Default: ${SCHEDULER_VARIABLE}, else an "
                              "embedded cluster on 127.0.0.1.")
    command.add_argument("--quiet", action="store_true", help="no progress bar")


def config_from_args(args: argparse.Namespace) -> DQNConfig:
    overrides = {f.name: getattr(args, f.name) for f in dataclasses.fields(DQNConfig)
                 if getattr(args, f.name) is not None}
    try:
        return DQNConfig(**overrides)
    except (TypeError, ValueError) as error:
        # config errors start with the field's name; name its flag too
        field = str(error).split(" ", 1)[0]
        raise CommandLineError(f"argument --{field.replace('_', '-')}: {error}") from None


def check_device(device: str) -> None:
    if device == "cuda":
        import torch

        if not torch.cuda.is_available():
            raise CommandLineError("argument --device: cuda was asked for, but torch finds no CUDA device")


def writable_folder(folder: Path, flag: str) -> None:
    """Create ``folder`` if needed and check that a file can be written in it, or one line naming it."""
    if folder.exists() and not folder.is_dir():
        raise CommandLineError(f"argument {flag}: {folder} exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise CommandLineError(f"argument {flag}: cannot write to {folder}: {error.strerror or error}") from None


def check_no_study(folder: Path, force: bool) -> None:
    """Refuse to overwrite a study in ``folder`` without --force, saying whether its manifest is damaged."""
    from ..storage.store import load_manifest

    if not (folder / "manifest.json").exists() or force:
        return
    try:
        load_manifest(folder)
    except ValueError as error:
        raise CommandLineError(f"argument --out: {error}; pass --force to train a new study into {folder}, "
                               "or remove the folder") from None
    raise CommandLineError(f"argument --out: {folder} already holds a study; "
                           "pass --force to replace it or choose another folder")


def run_train(args: argparse.Namespace) -> int:
    from ..storage.locking import LockedError, exclusive_lock
    from ..training.engines import choose_engine
    from ..training.executor import ExecutorError, scheduler_address
    from ..training.native.build import NativeBuildError
    from ..training.protocol import RunSpec
    from .errors import PipelineError
    from .run_store import ensure_runs

    variants = parse_variants(args.variants)
    standard = config_from_args(args)
    check_device(standard.device)
    if args.engine == "native" and standard.device != "cpu":
        raise CommandLineError(f"argument --engine: native runs on the CPU only, not --device {standard.device}")
    try:
        choose_engine(standard, args.engine)  # a refusal before anything is written; the store says a fallback
    except (ValueError, NativeBuildError) as error:
        raise CommandLineError(f"argument --engine: {error}") from None
    check_no_study(args.out, args.force)
    writable_folder(args.out, "--out")

    specs = [RunSpec(variant, seed, variant_config(variant, standard))
             for variant in variants for seed in range(args.seeds)]
    try:
        with exclusive_lock(args.out / ".lock", f"--out {args.out}"):
            # the cached-run path of reproduce and sweep: a killed train resumes with the runs it saved
            ensure_runs(args.out, specs, workers=args.workers, scheduler=args.scheduler, quiet=args.quiet,
                        log=print, engine=args.engine, threads=args.threads, retrain=args.force,
                        extra={"standard_config": standard.to_dict(), "command": args.argv})
    except LockedError as error:
        raise CommandLineError(f"argument --out: {error}") from None
    except ExecutorError as error:
        raise CommandLineError(f"argument --scheduler: {error}" if scheduler_address(args.scheduler)
                               else str(error)) from None
    except PipelineError as error:  # e.g. a phase-2 seed while the plan is not the recorded one
        print(f"python -m pendulum_dqn train: error: {error}", file=sys.stderr)
        return 1
    print(f"wrote {len(specs)} runs and {args.out / 'manifest.json'}")
    return 0


def parse_resolutions(text: str) -> list[int]:
    try:
        values = [int(part) for part in text.split(",")]
    except ValueError:
        raise CommandLineError(f"argument --resolutions: not a comma-separated list of integers: {text!r}") from None
    if any(v < 4 for v in values) or values != sorted(set(values)):
        raise CommandLineError(f"argument --resolutions: sizes must be >= 4 and strictly increasing, got {text!r}")
    return values


def run_baselines(args: argparse.Namespace) -> int:
    from ..agent.tabular import QLearningConfig
    from ..baselines.q_learning import q_learning
    from ..baselines.results import optimal_controller, save_optimal, save_q_learning
    from .baseline_store import Q_LEARNING

    config = config_from_args(args)
    resolutions = parse_resolutions(args.resolutions)
    try:
        q_config = QLearningConfig(step_size=args.step_size)
    except ValueError as error:
        raise CommandLineError(f"argument --step-size: {error}") from None
    writable_folder(args.out, "--out")

    with progress_bar(total=config.episodes, desc=f"Q-learning, {args.seeds} seeds", disable=args.quiet) as bar:
        def progress(report):
            bar.update(1)
            bar.set_postfix(mean_return=f"{report['mean_return']:.1f}")

        tabular = q_learning(list(range(args.seeds)), config=config, q_config=q_config, progress=progress)
    save_q_learning(args.out / Q_LEARNING, tabular)
    optimal = optimal_controller(config=config, resolutions=resolutions,
                                 progress=None if args.quiet else lambda line: print(line, file=sys.stderr))
    save_optimal(args.out / "optimal.npz", optimal)
    print(f"wrote {args.out / Q_LEARNING} ({len(tabular)} runs and manifest.json) and {args.out / 'optimal.npz'}")
    return 0


def run_sweep(args: argparse.Namespace) -> int:
    from ..storage.locking import LockedError, exclusive_lock
    from ..training.executor import ExecutorError
    from . import sweep
    from .errors import PipelineError
    from .notebooks import NOTEBOOKS, execute_notebook

    if not args.settings:
        raise CommandLineError("argument --set: give at least one FIELD=V1,V2,...")
    try:
        settings = [sweep.parse_setting(text) for text in args.settings]
        runs = sweep.grid(settings, parse_variants(args.variants), args.seeds, DQNConfig(episodes=args.episodes))
    except sweep.SweepError as error:
        raise CommandLineError(f"argument {error}") from None
    writable_folder(args.out, "--out")
    try:
        with exclusive_lock(args.out / ".lock", f"--out {args.out}"):
            trained = sweep.run_sweep(args.out, runs, workers=args.workers, scheduler=args.scheduler, quiet=args.quiet,
                                      log=lambda line: print(line, file=sys.stderr), command=args.argv)
            print(f"{args.out}: {len(runs)} runs in the grid, {trained} trained now", flush=True)
            if args.report:
                folder = args.out.resolve()
                execute_notebook(NOTEBOOKS / "08_sweep.py", folder / "notebook" / "08_sweep.ipynb",
                                 {"sweep_dir": str(folder), "figures_dir": str(folder / "figures")})
                print(f"wrote {args.out / 'notebook' / '08_sweep.ipynb'} and {args.out / 'figures'}")
    except LockedError as error:
        raise CommandLineError(f"argument --out: {error}") from None
    except ExecutorError as error:
        raise CommandLineError(f"argument --scheduler: {error}" if args.scheduler else str(error)) from None
    except PipelineError as error:
        print(f"python -m pendulum_dqn sweep: error: {error}", file=sys.stderr)
        return 1
    return 0


def run_reproduce(args: argparse.Namespace) -> int:
    from ..storage.locking import LockedError
    from .errors import PipelineError
    from .reproduce import reproduce

    build = args.build / "smoke" if args.smoke else args.build
    writable_folder(build, "--build")
    started = time.perf_counter()
    try:
        pdf = reproduce(build, smoke=args.smoke, workers=args.workers, scheduler=args.scheduler, quiet=args.quiet,
                        extend=args.extend, log=lambda line: print(line, flush=True))
    except (PipelineError, LockedError) as error:
        print(f"python -m pendulum_dqn reproduce: error: {error}", file=sys.stderr)
        return 1
    print(f"reproduced in {time.perf_counter() - started:.1f} s: {pdf}")
    return 0


def run_design(args: argparse.Namespace) -> int:
    from ..analysis.phase2_design import collapse_noise, design_power, plan_cost, run_multiply_adds
    from ..analysis.phase2_plan import COLLAPSE_NOISE_WINDOWS, CONFIRMED_LEVELS
    from ..storage.study import Study
    from .study_definition import confirmation_specs

    folders = [args.build / name for name in ("runs", "gap", "confirmation")]
    missing = [str(folder) for folder in folders if not (folder / "manifest.json").exists()]
    if missing:
        raise CommandLineError(f"argument --build: no phase-1 study at {', '.join(missing)}; run `nox -s reproduce` "
                               "first")
    try:
        studies = [Study.load(folder) for folder in folders]
    except (ValueError, OSError) as error:
        raise CommandLineError(f"argument --build: {error}") from None
    print(f"phase 2's design from phase 1's runs in {args.build}: whether the plan powers each test (and whether every "
          "named point reaches 0.8), the power of each named point at the plan's seeds, the seeds that give every "
          "point 0.8, and each verdict's chance at the pilot's estimate")
    print(f"{'test':<23} {'family':<8} {'powered':<13} {'seeds':>5} {'pilot sd':>8} {'named points: power':<48} "
          f"{'for 0.8':>7}  at the pilot's estimate")
    for entry in design_power(*studies):
        points = ", ".join(f"{p['verdict']} at {p['truth']:g}: {p['power']:.2f}" for p in entry["powers"])
        needed = entry["seeds_for_target"]
        expected = entry["at_pilot_estimate"]
        powered = f"{'yes' if entry['powered'] else 'no'} ({'met' if entry['meets_target'] else 'not met'})"
        print(f"{entry['id']:<23} {entry['family']:<8} {powered:<13} {entry['seeds']:>5} "
              f"{entry['pilot_sd']:>8.3f} {points:<48} {needed if needed is not None else '>120':>7}  "
              f"{entry['pilot_estimate']:.3g}: holds {expected['holds']:.2f}, not {expected['does not hold']:.2f}",
              flush=True)
    for window in COLLAPSE_NOISE_WINDOWS:
        noise = collapse_noise(studies[0], window=window)
        print(f"the collapse rule from fluctuation alone (on the scale of {window} evaluations): "
              + ", ".join(f"{variant} {rate:.1%}" for variant, rate in noise["rates"].items())
              + f"; the collapse test's per-seed value it gives: {noise['difference']:.3f}")
    phase1 = [*FULL.ablation_specs(), *FULL.gap_specs(),
              *confirmation_specs(CONFIRMED_LEVELS, FULL.config(), FULL.confirmation_seeds)]
    cost = plan_cost()
    print(f"the plan: {cost['runs']} runs, {cost['multiply_adds'] / 1e12:.2f} T multiply-adds; phase 1's ablation, "
          f"factorial and confirmation: {len(phase1)} runs, {sum(map(run_multiply_adds, phase1)) / 1e12:.2f} T")
    return 0


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = build_parser().parse_args(argv)
        args.argv = ["python", "-m", "pendulum_dqn", *argv]
        commands = {"train": run_train, "baselines": run_baselines, "sweep": run_sweep, "reproduce": run_reproduce,
                    "design": run_design}
        return commands[args.command](args)
    except CommandLineError as error:
        print(f"python -m pendulum_dqn: error: {error}", file=sys.stderr)
        return 2
