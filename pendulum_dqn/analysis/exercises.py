"""The answers to the notebooks' exercises, computed from the runs and maps the notebooks show.

Each function answers one question of an "Exercises" section (notebooks/03_baselines.py,
notebooks/04_ablation.py) in a sentence or two of Markdown, so that an answer cannot drift from the
numbers it reads.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from ..storage.study import Study
from . import numbers
from .evaluation import StateGrid
from .narration import full_torque_share, late_loss


def overestimation_answer(values: dict[str, np.ndarray], optimum: dict[str, np.ndarray], name: str) -> str:
    """Which named state's greedy value max_a Q(s, a) lies farthest above (or nearest below) the optimum's
    V*(s) = max_a Q*(s, a); ``values`` and ``optimum`` map a state's name to (A,) action values."""
    excess = {state: float(np.max(q) - np.max(optimum[state])) for state, q in values.items()}
    state = max(excess, key=excess.get)
    if excess[state] <= 0:
        return (f"At none of the three states does {name}'s value lie above V*; the nearest is {state}, "
                f"{numbers.plain(-excess[state])} below. A max over noisy estimates is biased upward on average, "
                "but a network can also underestimate where its data are poor.")
    return (f"{state}: {name} values it at {numbers.plain(excess[state])} above V*. The target takes the max over "
            "31 estimates of Q(s′, ·), each with its own error; the max favours whichever errs upward, so its "
            "expectation is at least the max of the true values (the max is convex: Jensen's inequality), and the "
            "bias feeds back through every later target. Double DQN picks the action with the online "
            "network and values it with the target network, so one network's error no longer chooses and scores "
            "the same action; notebook 05 tests it as one of the gap study's factors.")


def loss_rise_answer(study: Study, variant: str) -> str:
    """When the variant's median TD loss peaks, how the seeds' mean greedy value of the validation states
    (what the targets are made of) grew from the first evaluation to then, and where the loss ends."""
    loss = study.stacked(variant, "loss")  # (S, E), NaN before learning starts
    learning = ~np.isnan(loss).all(0)
    median = np.full(loss.shape[1], np.nan)
    median[learning] = np.nanmedian(loss[:, learning], 0)
    peak = int(np.nanargmax(median))  # 0-based episode
    evaluated = study.eval_episodes(variant)  # (V,) the episode each evaluation followed
    values = np.stack([run.eval_greedy_value.mean(1) for run in study.runs[variant]])  # (S, V)
    at_peak = int(np.searchsorted(evaluated, peak + 1, side="right")) - 1
    end = float(np.median(late_loss(study, variant)))  # the loss cell's figure
    ending = (f" Over the last tenth of training the seeds' median loss is {numbers.significant(end)} (the loss "
              f"cell's figure), against {numbers.significant(float(median[peak]))} for the median curve at its peak.")
    if at_peak <= 0:
        return (f"Not necessarily. The median loss peaks at episode {peak + 1}, before the first evaluation, so "
                "these runs do not show how the values had grown by then." + ending)
    return (f"Not necessarily. The median loss peaks at episode {peak + 1}. By then the network's mean value of the "
            f"validation states has grown from {numbers.plain(float(np.median(values[:, 0])))} at the first "
            f"evaluation to {numbers.plain(float(np.median(values[:, at_peak])))} (medians over seeds). The targets "
            "are made of these values, so as the policy reaches states worth more, the targets grow, and so can "
            "their errors." + ending)


def seeds_answer(scores: np.ndarray) -> str:
    """How many seeds would halve the 95% t-interval of the mean of (S,) scores, at their own σ."""
    n = len(scores)
    sigma = float(np.std(scores, ddof=1))

    def half_width(count: int) -> float:
        return float(stats.t.ppf(0.975, count - 1) * sigma / np.sqrt(count))

    target = half_width(n) / 2
    needed = next(count for count in range(n, 100 * n) if half_width(count) <= target)
    return (f"With σ = {numbers.plain(sigma)} over {n} seeds the interval's half-width is "
            f"{numbers.plain(half_width(n))}. It shrinks as σ/√n, so halving it takes about four times the seeds: "
            f"{needed} here (a little under {4 * n}, since the t quantile also falls as n grows). Halving the "
            "interval costs four times the compute; this is why the study plans its seeds from a power analysis.")


def bang_bang_answer(torques: np.ndarray, grid: StateGrid, upright_angle: float, max_torque: float = 5.0) -> str:
    """Where the optimal torque map (n_thetadot, n_theta, N·m) sits at the limit: over the whole map and
    inside the upright zone at low speed (|θ| < ``upright_angle``, |θ̇| < 1 rad/s), where it balances."""
    near = (np.abs(grid.theta)[None, :] < upright_angle) & (np.abs(grid.thetadot)[:, None] < 1.0)
    overall, balancing = full_torque_share(torques, max_torque), full_torque_share(torques[near], max_torque)
    return (f"It applies ±{numbers.setting(max_torque)} N·m in {numbers.percent(overall)}% of the map's states. Away "
            "from upright the task is to gain (or shed) energy as fast as the torque limit allows, and the fastest way "
            "is the largest torque in the direction of motion: a bang-bang policy. Near upright and slow "
            f"(|θ| < {numbers.plain(upright_angle)} rad, |θ̇| < 1 rad/s) it balances instead, and uses the limit in "
            f"{numbers.percent(balancing)}% of those states.")
