"""``python -m pendulum_dqn sweep``: a grid of config values × variants × seeds, on the Dask executor.

``--set learning_rate=3e-5,1e-4 --set target_period=10,100`` crosses every listed value of
every field; each cell of that grid is trained for every variant and seed. A variant is applied
after the grid's values, so a field the variant defines wins: no-target's ``target_period`` is
1 whatever the grid sets (its line is flat along that axis, a reference for the others).
Runs are cached like ``reproduce``'s (a file per run, named by its cache key) and
``DIR/manifest.json`` lists ``{group, seed, path, overrides, ...}`` for every run.
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

from ..agent.config import FIELD_TYPES, DQNConfig, variant_config
from ..training.protocol import RunSpec


class SweepError(ValueError):
    """A bad ``--set``: the message starts with the flag and names the field and the value."""


def parse_setting(text: str) -> tuple[str, list]:
    """``'FIELD=V1,V2,...'`` → (field, values), each value parsed as the field's type."""
    fields = {field.name: field for field in dataclasses.fields(DQNConfig)}
    name, equals, listed = text.partition("=")
    name = name.strip().replace("-", "_")
    if not equals:
        raise SweepError(f"--set {text!r}: expected FIELD=V1,V2,...")
    if name not in fields:
        raise SweepError(f"--set {text!r}: unknown field {name!r}; choose from {', '.join(fields)}")
    parts = [part.strip() for part in listed.split(",")]
    if not listed.strip() or not all(parts):
        raise SweepError(f"--set {name}: needs a non-empty comma-separated list of values, got {listed!r}")
    kind = FIELD_TYPES[fields[name].type]
    values = []
    for part in parts:
        try:
            values.append(parse_value(kind, part))
        except ValueError:
            raise SweepError(f"--set {name}: {part!r} is not a valid {kind.__name__}") from None
    if len(set(values)) != len(values):
        raise SweepError(f"--set {name}: a value is listed twice in {listed!r}")
    return name, values


def parse_value(kind: type, text: str):
    """``text`` as a value of ``kind``; a bool is 'true' or 'false' (bool('false') would be True)."""
    if kind is bool:
        if text.lower() not in ("true", "false"):
            raise ValueError(text)
        return text.lower() == "true"
    return kind(text)


def grid(settings: list[tuple[str, list]], variants: list[str], seeds: int, base: DQNConfig
         ) -> list[tuple[RunSpec, dict]]:
    """Every (run, the overrides the grid set for it), ordered by grid cell, variant, seed.

    Each cell's config is validated as a whole, so a value out of range is refused, named,
    before anything is trained.
    """
    names = [name for name, _ in settings]
    if len(set(names)) != len(names):
        raise SweepError(f"--set: a field is set twice ({', '.join(names)})")
    runs = []
    for values in itertools.product(*(values for _, values in settings)):
        overrides = dict(zip(names, values))
        try:
            config = dataclasses.replace(base, **overrides)
        except (TypeError, ValueError) as error:
            cell = ", ".join(f"{name}={value:g}" if isinstance(value, float) else f"{name}={value}"
                             for name, value in overrides.items())
            raise SweepError(f"--set {cell}: {error}") from None
        runs += [(RunSpec(variant, seed, variant_config(variant, config)), overrides)
                 for variant in variants for seed in range(seeds)]
    return runs


def sweep_name(settings: list[tuple[str, list]]) -> str:
    """A folder name for a sweep: its fields, e.g. 'learning_rate-target_period'."""
    return "-".join(name for name, _ in settings)


def run_sweep(out: Path, runs: list[tuple[RunSpec, dict]], *, workers: int, scheduler: str | None, log,
              quiet: bool, command: list[str]) -> int:
    """Train the runs that are missing from ``out``; write its manifest. Returns how many trained."""
    from .run_store import ensure_runs

    specs = [spec for spec, _ in runs]
    fields = sorted({name for _, overrides in runs for name in overrides})
    return ensure_runs(out, specs, workers=workers, log=log, quiet=quiet, scheduler=scheduler,
                       entries={i: {"overrides": overrides} for i, (_, overrides) in enumerate(runs)},
                       extra={"sweep": {"fields": fields, "command": command}})
