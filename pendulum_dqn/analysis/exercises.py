"""The answers to the notebooks' exercises, in words, from numbers the notebooks compute.

Each function answers one question of a notebook's "Exercises" section in a sentence or two of
Markdown, so that an answer cannot drift from the numbers it reads. Those of 01, 02 and 05 only word
the numbers their answer cell computes in view; those of 03 and 04 read the runs and maps they are
given.
"""

from __future__ import annotations

import numpy as np
from scipy import stats

from ..env.dynamics import PendulumConfig
from ..storage.study import Study
from . import numbers
from .evaluation import StateGrid
from .readouts import full_torque_share, late_loss


def numbered(answers: list[str], start: int = 1) -> str:
    """The answers as a Markdown list numbered as the exercises are, the first ``start``."""
    return "\n".join(f"{number}. {answer}" for number, answer in enumerate(answers, start=start))


# notebook 01: the environment

def holding_answer(pendulum: PendulumConfig, held_angle: float, half_turn_work: float, closest: float) -> str:
    """Up to which angle the largest torque holds the pendulum still (``held_angle``, rad), the work it
    does over half a turn (J) against the 2 m g l the bob needs, and how near upright (rad) the
    simulated pendulum comes held at full torque from hanging at rest."""
    weight = pendulum.mass * pendulum.gravity * pendulum.length  # m g l, N·m
    compared = "less" if half_turn_work < 2 * weight else "more"
    reached = (", outside the upright zone: a controller has to swing it back and forth to pump energy in."
               if closest > pendulum.upright_angle else ", inside the upright zone.")
    return (f"Up to θ = arcsin({numbers.setting(pendulum.max_torque)} / {numbers.plain(weight, 1)}) = "
            f"{numbers.plain(held_angle)} rad ({numbers.plain(np.degrees(held_angle), 1)}°) from upright. Over half a "
            f"turn the full torque does {numbers.setting(pendulum.max_torque)} · π = "
            f"{numbers.plain(half_turn_work, 1)} J of work, {compared} than the {numbers.plain(2 * weight, 1)} J the "
            "bob needs to rise by 2l. Held at full torque from hanging at rest, the simulated pendulum comes no nearer "
            f"upright than {numbers.plain(closest)} rad" + reached)


def free_fall_answer(pendulum: PendulumConfig, bottom_speed: float, simulated_peak: float) -> str:
    """The frictionless speed at the bottom of a fall from upright (rad/s), the simulated fall's peak,
    and whether either earns the speed penalty."""
    verdict = (f"Both are below {numbers.setting(pendulum.max_speed)}: only a torque that keeps adding energy spins "
               "the pendulum fast enough for the penalty." if max(bottom_speed, simulated_peak) < pendulum.max_speed
               else f"At least one is above {numbers.setting(pendulum.max_speed)}: a free fall earns the penalty.")
    friction = ", friction having taken a little. " if simulated_peak < bottom_speed else ". "
    return (f"ω = √(4g/l) = {numbers.plain(bottom_speed)} rad/s at the bottom; the falling run above reaches "
            f"{numbers.plain(simulated_peak)} rad/s" + friction + verdict)


def euler_answer(euler: tuple[float, float], rk4: tuple[float, float], rk4_error: float, horizon: int) -> str:
    """One explicit-Euler step (θ, θ̇) against RK4's from the same state and torque, and Euler's larger error
    as a multiple of ``rk4_error``, RK4's largest one-step error against the exact solution."""
    errors = abs(euler[0] - rk4[0]), abs(euler[1] - rk4[1])  # rad, rad/s
    return (f"Euler lands at θ = {numbers.plain(euler[0], 3)} rad, θ̇ = {numbers.plain(euler[1], 3)} rad/s; RK4 at "
            f"θ = {numbers.plain(rk4[0], 3)}, θ̇ = {numbers.plain(rk4[1], 3)}. Euler takes the speed and the "
            "acceleration at the start of the step as if they held for all of it (so a start at rest leaves θ where "
            f"it was). Its errors, {numbers.plain(errors[0], 3)} rad in θ and {numbers.plain(errors[1], 3)} rad/s in "
            f"θ̇, are up to {numbers.plain_scientific(max(errors) / rk4_error)} times RK4's largest one-step error "
            f"({numbers.plain_scientific(rk4_error)}), and an episode compounds them over {horizon} steps.")


def best_return_answer(horizon: int, gamma: float, horizon_return: float) -> str:
    """The discounted return of +1 a step over ``horizon`` steps, and forever."""
    return (f"(1 − γ^{horizon})/(1 − γ) = {numbers.plain(horizon_return)} over {horizon} steps, and 1/(1 − γ) = "
            f"{numbers.plain(1 / (1 - gamma))} forever (γ = {numbers.setting(gamma)}). No discounted return can pass "
            "the second, so a learned value above it overestimates (notebook 04 looks for that).")


# notebook 02: the agent

def ring_answer(held_steps: list[int]) -> str:
    """Which steps a full ring buffer holds, slot by slot, after more steps than its capacity."""
    capacity, last = len(held_steps), max(held_steps)
    newest, oldest = range(capacity, last + 1), range(last + 1 - capacity)
    return (f"Slots {', '.join(map(str, range(capacity)))} hold steps {', '.join(map(str, held_steps))}: steps "
            f"{' and '.join(map(str, newest))} overwrote steps {' and '.join(map(str, oldest))}, the oldest.")


def targets_answer(loss: float, rewards: np.ndarray, next_values: np.ndarray, gamma: float) -> str:
    """The TD loss with the discount ``gamma``, and its targets r + γ max Q_target(s′, ·) written out."""
    terms = [f"{numbers.setting(float(r))} + {numbers.setting(gamma)} · {numbers.setting(float(v))} = "
             f"{numbers.plain(float(r + gamma * v))}" for r, v in zip(rewards, next_values)]
    return f"{numbers.significant(loss)}: the targets become {' and '.join(terms)}."


def terminal_answer(loss: float, errors: np.ndarray, errors_before: np.ndarray) -> str:
    """The TD loss when the second transition ends the task (its target its reward alone)."""
    return (f"{numbers.significant(loss)}: the second target is its reward alone, so its error is "
            f"{numbers.plain(float(abs(errors[1])))} instead of {numbers.plain(float(abs(errors_before[1])))}.")


def exploration_answer(epsilons: dict[int, float], anneal_steps: int, episodes: int, steps: int,
                       random_actions: float) -> str:
    """ε after the given steps, and the expected random actions (ε summed) over the first ``episodes``
    episodes (``steps`` steps)."""
    at = " and ".join(f"{numbers.plain(epsilon)} after {step:,} steps" for step, epsilon in epsilons.items())
    return (f"ε = {at} (the schedule ends at {anneal_steps:,}). The first {episodes} episodes are {steps:,} steps, "
            f"so about {round(random_actions):,} of their actions are random: ε summed over the steps.")


def double_q_answer(chosen: int, chosen_value: float, targets: np.ndarray, loss: float, max_loss: float) -> str:
    """The double-Q targets and loss of the toy batch, against the loss with the max, and the code."""
    return (f"The online network picks action {chosen} at s′, which the target network values at "
            f"{numbers.plain(chosen_value)}, so the targets are {', '.join(numbers.plain(float(y)) for y in targets)} "
            f"and the loss {numbers.significant(loss)}, against {numbers.significant(max_loss)} with the max. In code: "
            "`chosen = q_values(online, next_states).argmax(-1, keepdim=True)`, then "
            "`rewards + γ * q_values(target, next_states).gather(-1, chosen)[..., 0]`; the package's own is "
            "`next_state_values` above.")


# notebook 05: the gap study

def effect_by_hand_answer(high: np.ndarray, low: np.ndarray, estimate: float) -> str:
    """A main effect by hand, the mean final score of the runs at the factor's high level minus the
    mean at its low (each (runs,)), against the table's estimate."""
    return (f"{numbers.plain(high.mean())} − {numbers.plain(low.mean())} = {numbers.signed(high.mean() - low.mean())} "
            f"over {len(high)} and {len(low)} runs; the table's estimate is {numbers.signed(estimate)}.")


def aliases_answer(letter: str, main_aliases: list[str], relation: list[str], pair: tuple[str, str], chain: list[str],
                   cells: int) -> str:
    """What factor ``letter``'s main effect is aliased with, and why the two-factor interactions of
    ``pair`` share one ``chain``."""
    return (f"{letter} = {' = '.join(main_aliases)}: the defining relation I = {' = '.join(relation)} multiplied by "
            f"{letter}. {pair[0]} and {pair[1]} form one chain ({' = '.join(chain)}): in all {cells} cells their "
            "columns are equal, so the runs measure only their sum.")


def holm_answer(tests: int, alpha: float, between: list[str]) -> str:
    """Holm's first threshold over ``tests`` p-values, and the effects that pass α alone but not once adjusted."""
    first = (f"α/{tests} = {numbers.p_value(alpha / tests)}. On the final score, ")
    if not between:
        return first + "no effect lies between the two: the adjustment overrules none of them."
    return (first + f"{' and '.join(between)} {'has' if len(between) == 1 else 'have'} p below α = "
            f"{numbers.setting(alpha)} but above it once adjusted: decided by one test alone, inconclusive among "
            f"the {tests}.")


# notebook 06: phase 2

def holm_moved_answer(test: dict | None, alpha: float) -> str:
    """What a verdict that Holm's adjustment turned inconclusive would have needed of its adjusted
    p-value; ``test`` one such test of phase 2's summary, None where there is none."""
    if test is None:
        return "No verdict here was moved by Holm's adjustment."
    return (f"Take \"{test['claim']}\": its adjusted p-value is {numbers.p_value(test['p_holm'])}. It would "
            f"have had to be at most α = {numbers.setting(alpha)}: Holm multiplies the smallest p-value of a "
            "family by its number of tests, the next by one fewer, and so on.")


# notebook 07: the report

def family_answer(alpha: float, tests: int) -> str:
    """The chance of at least one false verdict among ``tests`` independent tests at ``alpha``, no adjustment."""
    any_false = 1 - (1 - alpha) ** tests
    return (f"1 − (1 − {numbers.setting(alpha)})^{tests} = {numbers.plain(any_false, 3)}, about "
            f"{numbers.percent(any_false)}% against the {numbers.percent(alpha, 1)}% each test allows; Holm's "
            f"procedure keeps the family's chance at most {numbers.percent(alpha, 1)}%.")


def collapse_rate_answer(count: int, n: int, interval: tuple[float, float], seeds: int = 10) -> str:
    """The exact interval of a collapse rate of ``count`` in ``n`` seeds, and whether ``seeds`` seeds
    would show a collapse at that rate."""
    rate = count / n
    none_seen = (1 - rate) ** seeds  # the chance that ``seeds`` seeds show no collapse at that rate
    return (f"{count} of {n} seeds: {numbers.percent_interval(interval)}%. At a rate of {numbers.percent(rate)}%, "
            f"{seeds} seeds would show no collapse at all with probability {numbers.plain(none_seen)}, so {seeds} "
            "seeds " + ("could not reliably tell it from 0." if none_seen > 0.05 else "would almost always show one."))


def profile_answer(above: dict[str, float], threshold: float) -> str:
    """Each variant's share of seeds whose final score exceeds ``threshold``: the profile's height there."""
    shares = "; ".join(f"{variant} {numbers.percent(share)}%" for variant, share in above.items())
    return f"{shares}: the profile's height at τ = {numbers.setting(threshold)}."


# notebooks 03 and 04: the baselines and the ablation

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
            "31 estimates of Q(s′, ·), each with its own error. The max favours whichever errs upward, so its "
            "expectation is at least the max of the true values (the max is convex: Jensen's inequality). The "
            "bias then feeds back through every later target. Double DQN picks the action with the online "
            "network and values it with the target network, so one network's error no longer both chooses and "
            "scores the same action. Notebook 05 tests it as one of the gap study's factors.")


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
