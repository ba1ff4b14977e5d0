"""What each run's network estimated at each evaluation, to look inside late collapse (an exploratory
analysis, declared after the data: ``analysis.plan`` lists it among the deviations).

Per run and evaluation, from its run file (``training.protocol.RunResult``):

- ``validation``: the mean discounted greedy return over the validation states (the collapse curve);
- ``greedy_value``: max_a Q(s, a) averaged over the same states, the return the network expects,
  to set beside the optimum's value there;
- ``td_loss``: the mean TD loss over the training episodes since the previous evaluation;
- ``parameter_norm``: the L2 norm of all the network's weights;
- ``spin_share``: the share of the greedy validation steps that draw the speed penalty
  (|θ̇| above the bound of 15 rad/s: the pendulum spins);
- ``train_spin_share``: the same share of the training steps (exploration included) since the
  previous evaluation: how many penalised transitions entered the replay buffer (added after
  the other series' numbers had been read).

:func:`collapse_changes` compares each collapsed run's diagnostics just before and after its
collapse with the same windows of the runs of its variant that did not collapse.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..env.dynamics import SPEED_PENALTY
from ..storage.study import Study
from ..training.protocol import RunResult
from .collapse import collapse_index, collapsed
from .plan import COLLAPSE_MARGIN

SERIES = ("validation", "greedy_value", "td_loss", "parameter_norm", "spin_share", "train_spin_share")
"""The diagnostics of every run at every evaluation, in the order of the figure's rows."""
WINDOW = 5
"""Evaluations on each side of a collapse that :func:`collapse_changes` averages (50 episodes)."""


def penalty_steps(returns: np.ndarray, horizon: int, penalty: float = SPEED_PENALTY) -> np.ndarray:
    """How many steps of each greedy episode drew the speed penalty, from its undiscounted return.

    Each step earns 1 (upright), 0 or −penalty, so an episode with k penalised and u upright
    steps (u + k ≤ horizon) returns G = u − penalty·k. With horizon ≤ penalty the ranges of G
    for k = 0, 1, 2, … do not overlap, so k = ⌈max(−G, 0) / penalty⌉ exactly; returns (any
    shape) → int64 of the same shape.
    """
    if horizon > penalty:
        raise ValueError(f"the count is read off the return only while horizon ({horizon}) <= penalty ({penalty})")
    returns = np.asarray(returns, dtype=np.float64)
    return np.ceil(np.maximum(-returns, 0.0) / penalty).astype(np.int64)


def run_diagnostics(run: RunResult, horizon: int) -> dict[str, np.ndarray]:
    """The :data:`SERIES` of one run, each (V,) float64, one value per evaluation."""
    episodes = run.eval_episodes
    since = np.concatenate([[0], episodes[:-1]])  # the previous evaluation's episode (1-based)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # episodes before learning starts have no loss: NaN
        td_loss = np.array([np.nanmean(run.loss[start:end]) for start, end in zip(since, episodes)])
    penalised = penalty_steps(run.train_return, horizon)  # (E,) per training episode
    return {"validation": run.eval_discounted_return.mean(-1),
            "greedy_value": run.eval_greedy_value.mean(-1),
            "td_loss": td_loss.astype(np.float64),
            "parameter_norm": np.asarray(run.eval_parameter_norm, dtype=np.float64),
            "spin_share": penalty_steps(run.eval_return, horizon).mean(-1) / horizon,
            "train_spin_share": np.array([penalised[start:end].mean() / horizon
                                          for start, end in zip(since, episodes)])}


def group_diagnostics(study: Study, group: str, *, horizon: int, margin: float = COLLAPSE_MARGIN) -> dict:
    """Every run of ``group`` with its collapse flag and episode (``analysis.collapse``) and its
    :data:`SERIES`: {episodes (V,), runs: [{seed, collapsed, collapse_episode (None where the
    validation curve does not show it), <series>: (V,) lists}]} (the summary's ``collapse_diagnostics``)."""
    flags = collapsed(study.scores(group, "final"), study.scores(group, "best"), margin)
    episodes = study.eval_episodes(group)
    runs = []
    for run, flag in zip(study.runs[group], flags):
        series = run_diagnostics(run, horizon)
        index = collapse_index(series["validation"], margin) if flag else None
        runs.append({"seed": run.spec.seed, "collapsed": bool(flag),
                     "collapse_episode": None if index is None else int(episodes[index]),
                     **{name: [float(x) for x in values] for name, values in series.items()}})
    return {"episodes": [int(e) for e in episodes], "runs": runs}


def windows(episodes: np.ndarray, collapse_episode: int, window: int = WINDOW) -> tuple[slice, slice]:
    """The ``window`` evaluations up to the last one near the best (before) and the ``window`` from
    the collapse on (after), as slices of the evaluations (V,)."""
    at = int(np.flatnonzero(np.asarray(episodes) == collapse_episode)[0])
    return slice(max(0, at - window), at), slice(at, at + window)


def collapse_changes(diagnostics: dict[str, dict], window: int = WINDOW) -> dict[str, dict]:
    """Per series: how it moved across each collapse, against the runs that did not collapse.

    For each collapsed run with a collapse episode: the mean of the series over the ``window``
    evaluations from its collapse on minus the mean over the ``window`` before it. Beside it, the
    same windows of every run of the same variant that did not collapse (its change over the
    same episodes). Returns series → {collapsed: {n, median, rose}, kept: {n, median, rose}},
    ``rose`` counting the changes above zero; descriptive, with no test.
    """
    changes: dict[str, dict[str, list[float]]] = {name: {"collapsed": [], "kept": []} for name in SERIES}
    for entry in diagnostics.values():
        episodes = np.asarray(entry["episodes"])
        kept = [run for run in entry["runs"] if not run["collapsed"]]
        for run in entry["runs"]:
            if run["collapse_episode"] is None:
                continue
            before, after = windows(episodes, run["collapse_episode"], window)
            for name in SERIES:
                changes[name]["collapsed"].append(float(np.mean(run[name][after]) - np.mean(run[name][before])))
                changes[name]["kept"].extend(float(np.mean(other[name][after]) - np.mean(other[name][before]))
                                             for other in kept)
    return {name: {group: {"n": len(values), "median": float(np.median(values)) if values else None,
                           "rose": int(np.sum(np.asarray(values) > 0))}
                   for group, values in groups.items()}
            for name, groups in changes.items()}


def aligned(entry: dict, name: str, span: int) -> tuple[np.ndarray, np.ndarray]:
    """One series of every collapsed run of a variant with a collapse episode, aligned on it:
    offsets (2·span + 1,) in evaluations and values (n, 2·span + 1), NaN beyond a run's ends."""
    episodes = np.asarray(entry["episodes"])
    offsets = np.arange(-span, span + 1)
    rows = []
    for run in entry["runs"]:
        if run["collapse_episode"] is None:
            continue
        at = int(np.flatnonzero(episodes == run["collapse_episode"])[0])
        values = np.asarray(run[name])
        index = at + offsets
        inside = (index >= 0) & (index < len(values))
        row = np.full(len(offsets), np.nan)
        row[inside] = values[index[inside]]
        rows.append(row)
    return offsets, np.array(rows).reshape(len(rows), len(offsets))
