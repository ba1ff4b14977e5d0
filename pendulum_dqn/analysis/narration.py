"""The sentences a notebook prints after a figure: what it shows, in numbers from the data.

Each function words numbers a notebook has computed in view (or, for a few, reads them off the
runs it is given), so a notebook's reading of its figure is recomputed with the figure and cannot
drift from it. The quantities they word come from the notebooks' cells or from
``analysis.readouts``. They describe; a verdict is stated only where a pre-declared test
(``analysis.plan``) made it.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import numpy as np

from ..agent.config import DQNConfig, no_replay, no_target
from ..env.dynamics import SPEED_PENALTY, PendulumConfig, torque_of_action
from ..storage.study import Study
from . import numbers, phase2_plan
from .evaluation import Rollouts
from .plan import COLLAPSE_MARGIN
from .predictions import AS_PREDICTED, OPPOSITE, UNDECIDED, reading_counts
from .readouts import first_upright_step, full_torque_share
from .verdicts import INCONCLUSIVE


def listed(items: list[str]) -> str:
    """Items in prose: 'a', 'a and b', 'a, b and c'."""
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def sentence_source(function) -> str:
    """The source of one sentence function as a Markdown code block: how its words follow from its numbers."""
    return f"```python\n{inspect.getsource(function)}```"


def sentence_index(*functions) -> str:
    """Where each sentence function given is defined, a Markdown list of its name, its file relative to the
    project's root and its line, with its docstring's first sentence: a reader opens the file there to check
    every ``if`` that chooses a word."""
    root = Path(__file__).resolve().parents[2]
    lines = []
    for function in functions:
        path = Path(inspect.getsourcefile(function)).resolve().relative_to(root)
        summary = readable(" ".join((function.__doc__ or "").split()).split(". ")[0].rstrip("."))
        lines.append(f"- `{function.__module__.split('.')[-1]}.{function.__name__}` ({path}, line "
                     f"{inspect.getsourcelines(function)[1]}): {summary}.")
    return "\n".join(lines)


def side_of_zero(interval: tuple[float, float]) -> int:
    """+1 where an interval lies wholly above 0, −1 wholly below, 0 where it contains 0."""
    low, high = interval
    return 1 if low > 0 else -1 if high < 0 else 0


def readable(text: str) -> str:
    """A plan's or a docstring's words for a notebook: Sphinx roles (:func:`name`) and reST literals
    (``x``) as plain names, a code name in brackets after the words it names dropped (the plan's
    "replay's main effect (main_effect)"), and every decimal of more than four significant digits
    rounded to four (the plan's 12.0584 reads 12.06)."""
    text = re.sub(r":\w+:`([^`]+)`", r"\1", text)
    text = re.sub(r"\s*\((?:``)?[a-z]+(?:_[a-z]+)+(?:``)?\)", "", text)
    text = re.sub(r"``([^`]+)``", r"\1", text)
    return re.sub(r"(?<![\w.])\d+\.\d{2,}(?![\w.])",
                  lambda match: numbers.significant(float(match.group(0)))
                  if len(match.group(0).replace(".", "").lstrip("0")) > 4 else match.group(0), text)


def swing_up_sentence(steps: list[int | None]) -> str:
    """How many seeds' final policies swing the pendulum up from rest, and how fast: ``steps`` holds each
    seed's first upright step (``readouts.swing_ups``), None where it never gets there."""
    reached = [step for step in steps if step is not None]
    text = (f"From hanging down at rest, {len(reached)} of {len(steps)} seeds' final greedy policies reach "
            f"upright (|θ| < 0.1π) within the 100-step episode")
    if reached:
        text += f", after a median of {int(np.median(reached))} steps (range {min(reached)}–{max(reached)})"
    return text + "."


def two_shares_sentence(gap: dict, phase2: dict, optimum: float) -> str:
    """Why phase 1's and phase 2's verdicts on "the confirmed cell reaches 95% of the optimum" can differ:
    their denominators, seeds and test states. ``gap``: summary.json's gap study; ``phase2``: its phase 2;
    ``optimum``: the 100-step optimum of phase 2's test states."""
    first = gap["confirmation"]
    second = next(test for test in phase2["tests"] if test["id"] == "ConfirmedReachesTarget")
    low, high = (value / optimum for value in second["ci95"])
    return (f"The two verdicts on \"≥ 95% of the optimum\" differ in what they divide by and in their runs. "
            f"Phase 1's divides the confirmation's final scores by the optimal controller's return on phase 1's "
            f"test states ({numbers.plain(gap['ceiling'])}) and decides on {len(first['seeds'])} seeds: "
            f"{numbers.percent(first['share'], 1)}% {numbers.percent_interval(first['ci95'], 1)}, {first['verdict']}. "
            f"Phase 2's divides by the 100-step optimum of its own test states ({numbers.plain(optimum)}), the best "
            f"any policy can do there, on {second['seeds']} fresh seeds: "
            f"{numbers.percent(second['measured'] / optimum, 1)}% {numbers.percent_interval((low, high), 1)}, "
            f"{second['verdict']}. Phase 2's is the confirmatory verdict.")


ROMAN = {3: "III", 4: "IV", 5: "V", 6: "VI"}
"""A design's resolution, as it is written."""


def design_sentence(design: dict, ceiling: float) -> str:
    """The gap study's design in one sentence: its runs, cells, seeds, defining relation and resolution
    (``gap_summary``'s ``design``), and the optimum its shares divide by."""
    seeds = [seed for cell in design["cells"] for seed in cell["seeds"]]
    return (f"{design['runs']} runs in {len(design['cells'])} cells ({design['seeds_per_cell']} per cell), seeds "
            f"{min(seeds)} to {max(seeds)}; defining relation {' = '.join(['I', *design['defining_relation']])} "
            f"(resolution {ROMAN[design['resolution']]}). Shares below are of the optimal controller's "
            f"{numbers.plain(ceiling)} on the test states (phase 1's denominator, from notebook 03; phase 2's "
            "is the 100-step optimum, notebook 06).")


RESPONSE_WORDS = {"final": "final score", "best": "checkpoint score", "collapse": "collapse rate"}
"""The gap study's responses, as the notebooks name them."""


def confirmation_sentences(summary: dict) -> str:
    """The gap study's confirmation (``gap_summary``'s): the factors' final-score effects that chose the cell,
    why a factor that hurts another response is in it anyway, and what the cell's fresh seeds scored."""
    c = summary["confirmation"]
    final = [e for e in summary["effects"] if e["score"] == "final"]
    elsewhere = [e for e in summary["effects"] if e["score"] != "final" and e["verdict"] != "inconclusive"]
    text = "The cell's factors, by their final-score effects: " + ", ".join(
        f"{e['label']} {numbers.signed(e['estimate'])} ({e['verdict']})" for e in final) + "."
    if elsewhere:
        text += " On the other responses: " + ", ".join(
            f"{e['label']} {e['verdict']} the {RESPONSE_WORDS[e['score']]}" for e in elsewhere) + "."
    included = {label.strip() for label in c["label"].split(",")}
    against = [e for e in elsewhere if e["verdict"] == "hurts" and e["label"] in included]
    if against:
        by_label = {e["label"]: e for e in final}
        text += (" The cell keeps " + ", ".join(
            f"{e['label']} although it hurts the {RESPONSE_WORDS[e['score']]} (its final-score effect is "
            f"{numbers.signed(by_label[e['label']]['estimate'])})" for e in against)
            + ": the plan's rule sets each factor by its effect on the final score alone, however small.")
    return (text + f"\n\nPredicted best: **{c['label']}**. On seeds {c['seeds'][0]}–{c['seeds'][-1]} its final "
            f"score is {numbers.plain(c['final'])}, **{numbers.percent(c['share'], 1)}%** "
            f"{numbers.percent_interval(c['ci95'], 1)} of the optimum: \"reaches 95%\" **{c['verdict']}** "
            f"({numbers.p_clause(c['p'])}; design power {numbers.plain(c['design_power'])} at a true share of "
            f"{numbers.percent(summary['target_share'] + c['minimal_effect'])}%). "
            f"{c['collapse']['count']} of {c['collapse']['n']} confirmation runs collapse.")


def curves_sentence(tail: np.ndarray, final: np.ndarray, best: np.ndarray, collapsed: dict) -> str:
    """Where the greedy validation curve ends (``tail``, (S,) each seed's mean over the last 10% of
    training), how far the final and checkpoint test scores (S,) lie apart, and how many seeds collapse
    (``collapsed``: ``group_collapse``'s count)."""
    low, mean, high = (numbers.plain(value) for value in (tail.min(), tail.mean(), tail.max()))
    return (f"Over the last 10% of training the greedy validation return averages {mean} (seeds from {low} to "
            f"{high}). On the test states the final weights score {numbers.plain(final.mean())} and the checkpoints "
            f"{numbers.plain(best.mean())}; {collapsed['count']} of {collapsed['n']} seeds collapse (final more than "
            f"Δ = {numbers.setting(COLLAPSE_MARGIN)} below checkpoint).")


def training_trend_sentence(train: np.ndarray, window: int) -> str:
    """How the ε-greedy training return (S, E: each seed's discounted return of each episode) moved from the
    first ``window`` episodes to the last, averaged over seeds, and the reading a fall calls for: an ε-greedy
    return mixes random steps with the greedy policy's, so it can fall while the network learns."""
    first, last = float(train[:, :window].mean()), float(train[:, -window:].mean())
    text = (f"The ε-greedy training return averages {numbers.plain(first)} over the first {window} episodes and "
            f"{numbers.plain(last)} over the last {window} (discounted, mean over seeds).")
    if last >= first:
        return text
    return text + (" It fell. A possible reading, not tested here: as ε falls, more steps follow the greedy action "
                   "of a network that has made few updates. That policy need not beat random torques yet. The "
                   "greedy evaluations above show what it can do.")


def loss_sentence(name: str, late: dict[str, np.ndarray], rho: float | None) -> str:
    """A variant's TD loss late in training beside the other variants' in ``late`` (by name, (S,) each
    seed's ``readouts.late_loss``), and ``rho``, the rank correlation of its seeds' late loss with their final
    score (None: too few seeds): the loss is a regression error against a moving target, not a score."""
    loss = late[name]
    median, low, high = (numbers.significant(float(value)) for value in (np.median(loss), loss.min(), loss.max()))
    text = f"Over the last tenth of training {name}'s median TD loss is {median} (seeds from {low} to {high})"
    others = [f"{numbers.significant(float(np.median(values)))} for {other}" for other, values in late.items()
              if other != name]
    text += (", against " + ", ".join(others) if others else "") + "."
    if rho is None:
        return text
    text += (f" Across its {len(loss)} seeds the late loss and the final score have a rank correlation of "
             f"{numbers.plain(rho)}: ")
    moving = ("The loss measures how well the network fits targets that it keeps moving itself, not how good "
              "its greedy policy is.")
    if rho <= -0.5:
        return text + "seeds with a lower late loss tend to score higher. Even so, a loss is not a score. " + moving
    if rho <= -0.2:
        return text + "a lower loss goes only loosely with a higher score. " + moving
    return text + "the loss says little about which seeds play well. " + moving


def trajectory_sentence(rollout: Rollouts, name: str) -> str:
    """What one episode from rest does: when it first reaches upright and how long it stays."""
    step = first_upright_step(rollout)
    if step is None:
        return f"{name} does not reach upright from rest within the 100-step episode."
    upright = int((rollout.rewards[0] > 0).sum())
    return (f"{name} first reaches upright at step {step} and is upright for {upright} of the "
            f"{rollout.rewards.shape[-1]} steps.")


def integrator_sentence(errors: dict, tolerance: float = 1e-5) -> str:
    """What ``env.solve_ivp_env.integrator_errors`` found, against the study's tolerance."""
    rk4, course = errors["rk4_max_error"], errors["solve_ivp_rk45_max_error"]
    side = "below" if rk4 < tolerance else "above"
    closer = "closer to" if rk4 < course else "farther from"
    return (f"Over {errors['states']} random states, RK4's largest one-step error is "
            f"{numbers.plain_scientific(rk4)}, {side} the {numbers.plain_scientific(tolerance, 0)} the study asks for, "
            f"and {closer} the exact solution than the course's RK45 ({numbers.plain_scientific(course)}).")


def motion_sentence(rollout: Rollouts, name: str, max_speed: float = 15.0) -> str:
    """One episode in numbers: its largest speed, its steps upright, its over-speed penalties."""
    speeds = np.abs(rollout.states[0, :, 1])
    upright = int((rollout.rewards[0] > 0).sum())
    penalties = int((rollout.rewards[0] < 0).sum())
    return (f"{name}: the largest speed is {numbers.plain(speeds.max(), 1)} rad/s (the penalty starts above "
            f"{numbers.setting(max_speed)}), {upright} of {rollout.rewards.shape[-1]} steps are upright and "
            f"{penalties} are penalised.")


def sweep_sentence(cells) -> str:
    """Per variant, the sweep's best cell by mean score with its 95% interval (a screening, not a test)."""
    lines = []
    for variant in dict.fromkeys(cell.variant for cell in cells):
        best = max((cell for cell in cells if cell.variant == variant), key=lambda cell: cell.summary.mean)
        s = best.summary
        values = ", ".join(f"{name} = {numbers.setting(value) if isinstance(value, float) else value}"
                           for name, value in best.overrides)
        lines.append(f"{variant}: best at {values or 'the defaults'}, {numbers.plain(s.mean)} "
                     f"{numbers.interval((s.ci_low, s.ci_high))} over {len(best.seeds)} seeds")
    return "; ".join(lines) + ". A sweep screens: its best cell is chosen on the same runs it is scored on."


def torque_sentence(torques: np.ndarray, name: str, max_torque: float = 5.0) -> str:
    """How much of a torque map (n_thetadot, n_theta) in N·m lies at either limit (where a
    bang-bang policy mostly is) and at zero."""
    at_limit = full_torque_share(torques, max_torque)
    at_zero = float(np.mean(np.isclose(torques, 0.0)))
    return (f"{name} applies the largest torque (±{numbers.setting(max_torque)} N·m) in {numbers.percent(at_limit)}% "
            f"of the map's states and zero torque in {numbers.percent(at_zero)}%.")


def values_against_optimum_sentence(name: str, values: np.ndarray, optimal_values: np.ndarray, at_rest: float,
                                    optimal_at_rest: float) -> str:
    """The ranges of a learned value map and of V*'s (n_thetadot, n_theta) each, and their values hanging down
    at rest."""
    return (f"{name} values the map's states from {numbers.significant(values.min())} to "
            f"{numbers.significant(values.max())}, V* from {numbers.significant(optimal_values.min())} to "
            f"{numbers.significant(optimal_values.max())}. Hanging down at rest, {name} expects "
            f"{numbers.significant(at_rest)}, against V* = {numbers.significant(optimal_at_rest)}.")


def value_not_policy_sentence(value: float, optimal_value: float) -> str:
    """For a policy that never reaches upright from rest although its value of that state (``value``) lies
    close to V*'s (``optimal_value``): why a value can be right where its policy is wrong."""
    return (f"Yet its value of this very state, {numbers.significant(value)}, lies within "
            f"{numbers.significant(abs(value - optimal_value))} of V* = {numbers.significant(optimal_value)}. A value "
            "can be nearly right where the policy it implies is wrong: the greedy action depends on the differences "
            "between the actions' values, not on their level, and a network can get the level right and the "
            "differences wrong.")


ACTION_GAP_RATIO = 2.0
"""A learned Q's spread over the actions this many times the optimum's is read as error, not preference."""
FLAT_SPREAD = 0.05
"""Where Q* spreads over the actions by less than this (in discounted return), every torque is about as good."""


def action_values_sentence(values: dict[str, np.ndarray], optimum: dict[str, np.ndarray], torques: np.ndarray,
                           name: str) -> str:
    """Per named state, the network's greedy torque and greedy value max_a Q(s, a) against V*(s) = max_a Q*(s, a),
    what its torque is worth under Q* (the cost of the choice, read on the optimum's values, so that a tie in Q*
    costs nothing), and the spread of each over the actions; then, once, the states where every torque is about as
    good (Q* spreads by under FLAT_SPREAD) and those where the learned values spread over ACTION_GAP_RATIO times as
    far as Q*'s, so that their differences are mostly error and the argmax says little. ``values`` and ``optimum``
    map a state's name to (A,) action values, ``torques`` (A,) N·m."""
    parts, flat, noisy = [], [], []
    for state, q in values.items():
        best, optimal_best = int(np.argmax(q)), int(np.argmax(optimum[state]))
        top, optimal_top = float(q[best]), float(optimum[state][optimal_best])
        side = "above" if top > optimal_top else "below"
        gap = abs(top - optimal_top)  # below the values' rounding, with its own significant digits
        cost = optimal_top - float(optimum[state][best])  # ≥ 0: what the learned torque gives up under Q*
        spread, optimal_spread = float(np.ptp(q)), float(np.ptp(optimum[state]))
        worth = ("as much as the best" if cost < 5e-4 else
                 f"{numbers.plain(cost) if cost >= 0.005 else numbers.significant(cost)} less than the best, "
                 f"{numbers.plain(float(torques[optimal_best]))} N·m")
        optimal_text = f"over {numbers.significant(optimal_spread, 2)}" if optimal_spread >= 5e-4 else \
            "by under 0.001"
        parts.append(f"- **{state}**: {name} takes {numbers.plain(float(torques[best]))} N·m and values it at "
                     f"{numbers.plain(top)}, {numbers.plain(gap) if gap >= 0.005 else numbers.significant(gap)} "
                     f"{side} V* = {numbers.plain(optimal_top)}. Under Q* that torque is worth {worth}. Its values "
                     f"spread over {numbers.significant(spread, 2)} across the actions, Q*'s {optimal_text}.")
        if optimal_spread < FLAT_SPREAD:
            flat.append(state)
        elif spread > ACTION_GAP_RATIO * optimal_spread:
            noisy.append(state)
    readings, flat, noisy = [], [f"**{state}**" for state in flat], [f"**{state}**" for state in noisy]  # as bulleted
    if flat:
        readings.append(f"At {listed(flat)} Q* spreads by under {numbers.setting(FLAT_SPREAD)}. For the optimum every "
                        "torque there is about as good, so the network's choice costs little at that step. How far "
                        "its values lie from V* there is an error of their level, not of the choice.")
    if noisy:
        readings.append(f"At {listed(noisy)} the learned values spread over more than "
                        f"{numbers.setting(ACTION_GAP_RATIO)} times as far as Q*'s, so their differences between "
                        "actions are mostly error, and which action comes out on top says little.")
    return "\n".join(parts) + ("\n\n" + " ".join(readings) if readings else "")


def _first_torque() -> float:
    """The torque of action 0, the one an argmax over equal values takes (N·m)."""
    return float(torque_of_action(np.array([0]), PendulumConfig())[0])


def table_ties_sentence(no_choice: np.ndarray, name: str) -> str:
    """For a tabular run: the share of the map's states whose table cell holds the same value for every action
    (never updated, or updated alike; ``no_choice`` (n_thetadot, n_theta), ``readouts.tied_table_states``),
    where the greedy torque is the argmax's first action by default, not a choice."""
    tied = float(np.mean(no_choice))
    return (f"{numbers.percent(tied)}% of the map's states fall in cells of {name}'s table whose "
            f"{PendulumConfig().n_actions} values are all equal. There the argmax takes the first action, "
            f"{numbers.plain(_first_torque())} N·m, by default. Read the torque map there as the table's start, not "
            "as a choice.")


def value_sentence(values: np.ndarray, at_rest: float, name: str) -> str:
    """The range of a value map (n_thetadot, n_theta) and the value of hanging down at rest."""
    return (f"{name} values the map's states from {numbers.significant(values.min())} to "
            f"{numbers.significant(values.max())}; hanging down at rest it expects {numbers.significant(at_rest)}.")


def bound_sentence(values: np.ndarray, gamma: float) -> str:
    """Whether a value map (n_thetadot, n_theta) stays below 1/(1 − γ), the most any discounted return
    can be when a step earns at most +1: a value above it is overestimation."""
    bound, top = 1 / (1 - gamma), float(values.max())
    remedy = ("the max over noisy estimates in the TD target biases them upward, and double DQN (a factor of the "
              "gap study, 05) is designed to remove that bias")
    limit = f"{numbers.plain(bound, 0)} = 1/(1 − γ), the most any discounted return can be (a step earns at most +1)"
    if top > bound:
        return (f"Its largest value, {numbers.plain(top)}, exceeds {limit}: the network overestimates there. "
                f"A likely cause: {remedy}.")
    return (f"Its largest value, {numbers.plain(top)}, stays below {limit}. So the bound alone shows no "
            "overestimate here. A value below it can still lie above the true value: compare with V*.")


def epsilon_sentence(config) -> str:
    """Where the ε schedule starts and ends, and over what share of training it anneals."""
    from ..agent.schedules import epsilon_at

    steps = config.episodes * 100
    settled = next((step for step in range(0, steps + 1, 100)
                    if epsilon_at(step, config) <= config.epsilon_end + 1e-9), None)
    if settled is None:
        where = f"has not reached {numbers.setting(config.epsilon_end)} by the end of training"
    else:
        where = (f"reaches {numbers.setting(config.epsilon_end)} at step {numbers.plain(settled)} "
                 f"({numbers.percent(settled / steps)}% of training)")
    return f"ε starts at {numbers.plain(epsilon_at(0, config))} and {where}."


def ablation_sentence(data: dict) -> str:
    """Each variant's final test score with its interval and its share of the optimum, from summary.json."""
    parts = []
    for variant in data["variants"]:
        entry = data["agents"][variant]
        final, share = entry["final_discounted"], entry.get("fraction_of_optimum")
        text = f"{variant} {numbers.plain(final['mean'])} {numbers.interval(final['ci95'])}"
        parts.append(text + (f" ({numbers.percent(share['mean'])}% of the optimum)" if share else ""))
    return "Final discounted return on the test states: " + "; ".join(parts) + "."


def profile_sentence(scores: dict[str, np.ndarray], optimum: float, share: float = 0.9) -> str:
    """Per variant, how many runs end above ``share`` of the optimum (a reading of the performance profile)."""
    parts = [f"{name} {int(np.sum(values > share * optimum))} of {len(values)}" for name, values in scores.items()]
    return (f"Runs whose final score exceeds {numbers.percent(share)}% of the optimum "
            f"({numbers.plain(share * optimum)}): " + ", ".join(parts) + ".")


def collapse_sentence(collapse: dict, variants) -> str:
    """How many runs of each variant collapsed, and how late, from summary.json's ``collapse``."""
    parts = []
    for variant in variants:
        entry = collapse[variant]
        late = [episode for episode in entry["episodes"] if episode is not None]
        text = f"{variant} {entry['count']} of {entry['n']}"
        parts.append(text + (f" (median collapse episode {int(np.median(late))})" if late else ""))
    return "Runs that collapse (descriptive, not a test): " + "; ".join(parts) + "."


def robustness_sentence(rows: list[dict], names: dict[str, str]) -> str:
    """Which claims (``names``: id → the claim in words) keep one decided verdict across every margin and score of
    the robustness table, which stay inconclusive in every column (undecided under every choice, not robust), and
    which change."""
    verdicts = {names[row["id"]]: {*row["margins"].values(), *row["scores"].values()} for row in rows}
    steady = [name for name, seen in verdicts.items() if len(seen) == 1 and seen != {INCONCLUSIVE}]
    undecided = [name for name, seen in verdicts.items() if seen == {INCONCLUSIVE}]
    moving = [name for name, seen in verdicts.items() if len(seen) > 1]
    text = f"The same decided verdict in every column: {'; '.join(steady) or 'no claim'}."
    if undecided:
        text += f" Inconclusive in every column, so undecided whatever the choice: {'; '.join(undecided)}."
    return text + f" A verdict that changes with the margin or the score: {'; '.join(moving) or 'no claim'}."


def interaction_sentence(interactions: list[dict]) -> str:
    """The largest two-factor alias chain and how many chains' intervals clear 0 (exploratory)."""
    top = max(interactions, key=lambda entry: abs(entry["estimate"]))
    clear = sum(1 for entry in interactions if entry["ci95"][0] > 0 or entry["ci95"][1] < 0)
    low, high = (numbers.signed(bound) for bound in top["ci95"])
    return (f"Exploratory: the largest chain is {' = '.join(top['names'])}, {numbers.signed(top['estimate'])} "
            f"[{low}, {high}]; {clear} of {len(interactions)} chains' unadjusted intervals exclude 0.")


_STANDARD = DQNConfig()
_NO_REPLAY = no_replay(_STANDARD)

VARIANT_WHY = {
    "standard": (
        "Nothing: this is the course's DQN, the reference the other three are read against. Each update "
        f"draws a minibatch of {_STANDARD.batch_size} transitions from a ring buffer of the last "
        f"{numbers.plain(_STANDARD.replay_capacity)}, and the TD target comes from a copy of the network refreshed "
        f"every {_STANDARD.target_period} steps.",
        "Replay breaks the correlation between successive transitions (one minibatch mixes many episodes) and "
        "reuses each transition many times. The target network holds the regression target still between "
        "copies, so the network does not chase its own moving estimates.",
        "If both mechanisms help here, this variant should learn the most reliably of the four: a rising "
        "validation curve with a narrow band across seeds, and few runs that end far below their best.",
        "The width of the greedy curve's band (the spread over seeds), and the maps: they are the pattern "
        "the other three variants' maps are set against."),
    "no-target": (
        f"The target network: the copy is refreshed after every step (`target_period = "
        f"{no_target(_STANDARD).target_period}`), so the TD target "
        "moves with every update of the network it trains.",
        "Bootstrapping from the network being updated can feed its errors back into its own targets; the "
        "target network's delay damps that feedback. Replay is still on, and it already averages the targets "
        "over many states.",
        "If the delay matters on this task, the curves should fluctuate more than standard's and the final "
        "score should fall; the course claims it performs similarly to standard, erratically at first.",
        "The first half of the greedy curve, for ups and downs; the TD loss, whose target now moves every step; "
        "and the Q curves, for values above 1/(1 − γ). With a moving target an overestimate can feed on itself."),
    "no-replay": (
        f"The replay buffer's memory: it holds one minibatch, the last {_NO_REPLAY.replay_capacity} transitions, "
        "so every update trains on the most recent, strongly correlated steps. Each transition is drawn about "
        # a full buffer of any size: batch_size draws a step among `capacity` slots, over `capacity` steps
        f"{_STANDARD.batch_size} times, as in standard, but within the {_NO_REPLAY.replay_capacity} updates it "
        f"stays in the buffer rather than over {numbers.plain(_STANDARD.replay_capacity)}.",
        "Correlated minibatches make each gradient follow the current trajectory, and old experience is "
        "forgotten within about one episode, so the network can unlearn the states it no longer visits.",
        "If replay's decorrelation and memory matter here, the seeds should spread more than standard's, "
        "more runs should end far below their best, and the final score should fall; the course calls "
        "replay critical.",
        "The width of the band and the count of collapsed seeds; the visitation map, for a policy that "
        "stops reaching upright; and the swing-up from rest. A policy visits the swing-up's states only early in "
        f"an episode, so a buffer of the last {_NO_REPLAY.replay_capacity} steps soon holds none of them."),
    "no-replay-no-target": (
        "Both: the buffer holds one minibatch and the target is refreshed after every step.",
        "Each mechanism guards against a different failure (correlated data, a moving target); without "
        "either, nothing damps the feedback of a correlated, self-referential regression.",
        "If the two protect against different failures, removing both should hurt most of the four, and "
        "the collapse of a run should be most common here.",
        "The level of the greedy curve against the other three variants', the share of seeds that swing "
        "up from rest, and the value map beside V*. Where the two maps differ most, the learned values mean least."),
}
"""Per variant: what it removes, the mechanism that should matter, what to expect and where to look,
written before any result (04_ablation states them ahead of its outputs, which may contradict them)."""


def variant_why(variant: str) -> str:
    """A variant's Markdown paragraph: what is removed, why it should matter, what to expect, and
    where in the notebook to look."""
    removed, mechanism, expectation, where = VARIANT_WHY[variant]
    return (f"**What this variant removes.** {removed}\n\n**Why it should matter.** {mechanism}\n\n"
            f"**What to expect** (a prediction, before the results). {expectation}\n\n**Where to look.** {where}")


def gap_decided_sentence(effects: list[dict], power: dict) -> str:
    """Which factors the gap study decided on each response, and what its design power on the final
    score says about the rest."""
    parts = []
    for response in ("final", "best", "collapse"):
        found = [e for e in effects if e["score"] == response and e["verdict"] != "inconclusive"]
        named = ", ".join(f"{e['label']} {e['verdict']} ({numbers.signed(e['estimate'])})" for e in found)
        parts.append(f"On the {response} {'rate' if response == 'collapse' else 'score'}, "
                     f"{named or 'no factor is decided'}.")
    text = (" ".join(parts) + f" Design power at an effect of {numbers.setting(power['effect'])} on the final "
            f"score: {numbers.plain(power['design_power'])} (MDE {numbers.plain(power['mde'])})")
    if power["design_power"] < 0.8:
        return text + (": below 0.8, so an inconclusive verdict on the final score says mostly that this design "
                       "could not tell, not that the factor does nothing.")
    return text + "."


def holm_sentence(claims: list[dict]) -> str:
    """How many claims Holm's adjustment leaves decided, and which it turns inconclusive."""
    changed = [c["name"] for c in claims if c["verdict"] != c["verdict_unadjusted"]]
    decided = sum(c["verdict"] != "inconclusive" for c in claims)
    return (f"{decided} of {len(claims)} claims are decided after Holm's adjustment; the adjustment leaves "
            f"{', '.join(changed) or 'no claim'} inconclusive that its raw interval decided.")


def late_collapse_sentence(collapse: dict, episodes: int, groups) -> str:
    """How many dated collapses of ``groups`` (``summary.json``'s ``collapse``, per group) fall in the last
    5% of ``episodes``, where phase 1's rule counts one low evaluation."""
    dated = [e for group in groups for e in collapse[group]["episodes"] if e is not None]
    late = sum(e >= 0.95 * episodes for e in dated)
    return (f"{late} of these {len(dated)} dated collapses fall in the last 5% of training (episode "
            f"{numbers.plain(round(0.95 * episodes))} or later), where one low evaluation is enough. So this rule "
            "cannot tell a lasting collapse from a last dip. Phase 2's plan (06) counts a collapse only when it "
            "persists over a window of evaluations.")


def readout_answer(windows: dict, optimum: float) -> str:
    """Why the course's likely readout (``windows``: window → {"median", …}, one arm's) can exceed the optimum:
    the best of many noisy moving averages, read against a mean over fixed states."""
    reason = ("It is the best of many overlapping windows of noisy ε-greedy episodes, each from its own random "
              "start, some of them easy; the optimum is a mean over fixed test states. The maximum of many noisy "
              "averages tends to lie above their mean, whatever the policy.")
    if not windows:
        return "This build's runs are too short for the readout's windows. " + reason
    window, entry = min(windows.items(), key=lambda item: int(item[0]))
    return (f"Its median best {window}-episode average is {numbers.plain(entry['median'])} against an optimum of "
            f"{numbers.plain(optimum)}. " + reason)


def adjusted_verdicts_sentence(tests: list[dict], alpha: float) -> str:
    """For each test whose interval decided but whose Holm-adjusted p-value did not (phase 2's ``tests``),
    why its verdict is inconclusive: the same interval, read against a stricter level."""
    moved = [t for t in tests if t["verdict_unadjusted"] != t["verdict"]]
    if not moved:
        return "Every verdict is the one its interval gives alone: Holm's adjustment changed none."
    sizes = {family: sum(t["family"] == family for t in tests) for family in {t["family"] for t in moved}}
    parts = [f"\"{t['claim']}\" ({t['verdict_unadjusted']} by its interval alone; adjusted p = "
             f"{numbers.p_value(t['p_holm'])})" for t in moved]
    families = ", ".join(f"the {family} family holds {count} tests" for family, count in sorted(sizes.items()))
    return (f"Holm's adjustment changed {len(moved)} of {len(tests)} verdicts to inconclusive: " + "; ".join(parts)
            + f". Each interval lies on one side of its rule. But a test that shares its family with others must pass "
            f"a stricter level, so that the chance of any false verdict in the family stays at α = "
            f"{numbers.setting(alpha)} ({families}). The adjusted p-value decides, not the interval alone.")


def erratic_measures_sentence(phase1: Study, pilot: float, measured: float) -> str:
    """Why "more erratic early" reads 3.4 in phase 1 and about 1 in phase 2: two measures. Phase 1's
    worded claim, computed on ``phase1``'s runs, against phase 2's fluctuation on phase 1's runs
    (``pilot``) and on its own (``measured``)."""
    from .claims import worded_claims

    early = next(claim for claim in worded_claims() if claim.id == "TargetErraticEarly")
    phase1_value = float(np.mean(early.values(phase1)))
    phase1_text, pilot_text, measured_text = (numbers.plain(value) for value in (phase1_value, pilot, measured))
    return (f"\"More erratic early\" is measured two ways. Phase 1's course-worded "
            "test, added after its data, took the *instability*, the mean |change| between successive evaluations "
            "over the first half of training, which counts every rise of a learning curve: removing the target "
            f"network raises it by {phase1_text} on phase 1's runs (averaged over with and without replay). Phase "
            "2's plan takes the *fluctuation* about each curve's running median (notebook 04's), which a steady "
            f"rise does not count: {pilot_text} on the same runs, the pilot, and {measured_text} on phase 2's. "
            f"Phase 1's {phase1_text} and the pilot's {pilot_text} come from the same runs: they differ because the "
            "measures do.")


def unseen_states_sentence(learned: np.ndarray, optimal: np.ndarray, name: str, penalty: float = SPEED_PENALTY) -> str:
    """Where the learned value map (n_thetadot, n_theta) lies far above V*'s minimum: the states from which
    every policy breaks the speed bound, which a greedy policy that balances never visits."""
    low, lowest = float(learned.min()), float(optimal.min())
    if lowest > -penalty / 10 or low < lowest / 2:
        return ""
    return (f"V* falls to {numbers.significant(lowest)} at the map's fastest speeds, states from which every policy "
            f"exceeds the speed bound and pays −{numbers.plain(penalty, 0)} a step; the lowest value of {name} is "
            f"{numbers.significant(low)}, far above it. A policy reaches those speeds only by spinning the pendulum "
            "up (the visitation map below shows where this one goes). So few of the transitions it learned from "
            "come from there, and a value network learns only the states its data cover.")


def trial_sentence(tried: Study, studied: str, changed: str) -> str:
    """A try-it cell's reading: how far the change moved the mean final score of ``tried``'s group
    ``changed`` from ``studied``'s, and each seed's (the groups' seeds in the same order), set against how far
    the seeds of one configuration lie apart. With a few seeds and no interval, a shift within that spread
    cannot be told from the seed."""
    before, after = tried.scores(studied, "final"), tried.scores(changed, "final")  # (S,) each
    shift = float(after.mean() - before.mean())
    spread = float(max(np.ptp(before), np.ptp(after)))
    if abs(shift) <= spread:
        verdict = "within that spread, so at this length it cannot be told from the seed"
    else:
        verdict = ("beyond that spread: a hint worth a longer run, though " + numbers.plain(len(before))
                   + " seeds give no interval")
    by_seed = listed([numbers.signed(change) for change in after - before])  # the same seeds, in order
    return (f"The change moved the mean final score by {numbers.signed(shift)} (from {numbers.plain(before.mean())}"
            f" to {numbers.plain(after.mean())}); seed by seed, {by_seed}. The seeds of one configuration lie up to "
            f"{numbers.plain(spread)} apart. The shift is {verdict}.")


FULL_TORQUE_MARGIN = 0.25
"""How far apart two policies' shares of states at full torque must lie for one to read as pushing at the
limit less or more often than the other."""


def full_torque_sentence(learned: float, optimal: float, score_share: float) -> str:
    """A torque map read against the optimum's: ``learned`` and ``optimal``, the shares of the map's states
    at ±5 N·m; ``score_share``, the seeds' mean final score as a share of the optimum's. A policy far from
    bang-bang that scores near the optimum gets a second sentence: pushing differently can earn the same."""
    if learned < optimal - FULL_TORQUE_MARGIN:
        reading = ("in many states where the optimum pushes with all it has, the learned policy uses an "
                   "intermediate torque")
    elif learned > optimal + FULL_TORQUE_MARGIN:
        reading = "the learned policy is at the limit more often than the optimum"
    else:
        reading = "the learned policy is at the limit about as often as the optimum"
    text = (f"The learned policy applies full torque in {numbers.percent(learned)}% of the map's states, the "
            f"optimal controller in {numbers.percent(optimal)}%: {reading}.")
    if learned < optimal - FULL_TORQUE_MARGIN and score_share >= 0.85:
        text += (f" Yet its seeds' final scores reach {numbers.percent(score_share)}% of the optimal "
                 "controller's: policies that push very differently can earn nearly the same return, since the "
                 "return counts where the pendulum goes, not how hard it is pushed there.")
    return text


def overestimate_sentence(name: str, expected: np.ndarray, earned: np.ndarray, interval: tuple[float, float],
                          truncation: float) -> str:
    """The last evaluation's expected value against the earned return: ``expected`` and ``earned`` (S,), each
    seed's mean over the validation states of max_a Q(s₀, a) and of its greedy discounted return;
    ``interval``, the 95% interval of their mean difference; ``truncation``, the most that stopping an episode
    can take off an endless return. An overestimate is named only where the interval lies above it."""
    gap, (low, high) = float(np.mean(expected - earned)), interval
    if low > truncation:
        reading = (f"it overestimates its own policy by {numbers.plain(gap)} [{numbers.plain(low)}, "
                   f"{numbers.plain(high)}] on average over the seeds, more than the {numbers.plain(truncation)} "
                   "that stopping episodes can explain")
    elif high < 0:
        reading = (f"it underestimates its own policy by {numbers.plain(-gap)} [{numbers.plain(-high)}, "
                   f"{numbers.plain(-low)}] on average over the seeds")
    else:
        reading = (f"the two agree within the interval of their mean difference, {numbers.signed(gap)} "
                   f"[{numbers.signed(low)}, {numbers.signed(high)}]")
    # means, not medians: the difference of the two means is the mean difference the interval is about
    return (f"At the last evaluation the network of {name} expects {numbers.plain(np.mean(expected))} and its greedy "
            f"policy earns {numbers.plain(np.mean(earned))} (means over seeds; the plot draws medians). So {reading}.")


def against_standard_sentence(name: str, scores: np.ndarray, standard_scores: np.ndarray,
                              interval: tuple[float, float], collapsed: dict[str, dict]) -> str:
    """A variant's final scores read against standard's on the same seeds: ``scores`` and ``standard_scores``
    (S,), seed-aligned; ``interval``, the 95% interval of their mean difference; ``collapsed``, each group's
    collapse count of n seeds (``ablation.group_collapse``). Which side of 0 the interval lies on is a reading,
    not a test. Standard itself gets its own collapse count."""
    def count(group: str) -> str:
        return f"{collapsed[group]['count']} of {collapsed[group]['n']}"

    if name == "standard":
        return (f"This is standard itself: {count(name)} seeds collapse. The other variants' notebooks set their "
                "scores against these.")
    (low, high), difference = interval, float(np.mean(scores - standard_scores))
    side = {-1: "below", 1: "above", 0: "on both sides of"}[side_of_zero(interval)]
    spread, standard_spread = (numbers.plain(np.std(values, ddof=1)) for values in (scores, standard_scores))
    return (f"Against standard on the {len(scores)} seeds they share, {name} differs by {numbers.signed(difference)} "
            f"[{numbers.signed(low)}, {numbers.signed(high)}], an interval {side} 0. Its seeds spread by "
            f"σ = {spread} (standard's {standard_spread}), "
            f"and {count(name)} collapse (standard's {count('standard')}). A reading, not a test: 06 and 07 test the "
            "claims.")


def variant_findings(name: str, share: float, against: tuple[float, tuple[float, float]] | None,
                     collapsed: dict[str, dict], lasting: np.ndarray, predicted: list[dict],
                     swing_ups: list[int | None]) -> str:
    """What one copy of 04 found for variant ``name``, in a few sentences read from its own numbers: ``share``,
    its mean final score over the optimal controller's; ``against``, its mean difference from standard on shared
    seeds with that mean's 95% interval (None for standard); ``collapsed``, phase 1's counts (``group_collapse``) of
    it and standard; ``lasting`` (S,), 1 where a seed collapsed by phase 2's rule (``phase2_plan.arm_collapsed``);
    ``predicted``, its predictions read against the runs (``predictions.prediction_rows``); ``swing_ups``, each
    seed's first upright step from rest or None."""
    own, standard = collapsed[name], collapsed["standard"]
    text = f"{name}'s final weights earn {numbers.percent(share)}% of the optimal controller's return on average."
    if against is not None:
        difference, interval = against
        side = {-1: "an interval below 0", 1: "an interval above 0",
                0: "an interval containing 0: not told apart from standard by these seeds"}[side_of_zero(interval)]
        text += f" Seed by seed they differ from standard's by {numbers.effect(difference, interval)}, {side}."
    text += (f" {own['count']} of {own['n']} seeds collapse by phase 1's rule and {int(lasting.sum())} by phase 2's, "
             "which asks that the fall last" + ("." if name == "standard" else
                                                f" (standard: {standard['count']} by phase 1's)."))
    reached = sum(step is not None for step in swing_ups)
    text += f" {reached} of {len(swing_ups)} final policies swing the pendulum up from rest."
    counts = reading_counts(predicted)
    return text + (f" Of the {len(predicted)} predictions made before the results, {counts[AS_PREDICTED]} came out "
                   f"as predicted, {counts[OPPOSITE]} the opposite way and {counts[UNDECIDED]} undecided."
                   if predicted else "")


def no_choice_sides_sentence(no_choice: np.ndarray, grid) -> str:
    """Where a tabular policy's states without a choice lie: ``no_choice`` (n_thetadot, n_theta) on ``grid``
    (``readouts.tied_table_states``), and the share of them at positive speeds. The task is symmetric under
    (θ, θ̇) → (−θ, −θ̇), so a strong lean to one half is read, as a likely cause and not a test, as the tie's
    default action: the first, the most negative torque."""
    if not no_choice.any():
        return "Every state of the map has a choice."
    first = numbers.plain(_first_torque())
    share = float(no_choice[grid.thetadot > 0].sum() / no_choice.sum())
    text = f"Of the states without a choice, {numbers.percent(share)}% lie at positive speeds (θ̇ > 0, the upper half)."
    if share >= 2 / 3:
        return text + (
            " The task is the same mirrored (θ and θ̇ to −θ and −θ̇), so the lean is likely the default's. With no "
            f"choice the table pushes at {first} N·m. That slows a positive swing, which then moves out of those "
            "states; it speeds a negative one on into states that then get updated. Breaking ties at random would "
            "test it.")
    if share <= 1 / 3:
        return text + " The lean runs against the default's push; this notebook does not read its cause."
    return text + " They lie on both sides, with no lean for the default to explain."


def optimum_sentence(horizon, controller: float, *, planned: bool) -> str:
    """The build's 100-step optimum of phase 2's test states (a ``baselines.finite_horizon``
    FiniteHorizonOptimum) read against the plan's, and against the optimal controller's return
    ``controller`` on phase 1's test states (notebook 03). ``planned`` is a full build's: the plan's
    states and grids, so its numbers can be set against the plan's."""
    found = (f"Richardson's limit: {numbers.significant(horizon.optimum)} (observed order "
             f"{numbers.significant(horizon.order, 3)}; the finest grid lies "
             f"{numbers.significant(horizon.error_bound, 2)} from it). The finest grid's greedy policy, played on the "
             f"simulator, earns {numbers.significant(horizon.greedy_return)}: a policy's return, so the true optimum "
             "is at least that.")
    if not planned:
        return found + (" (A smoke build: coarser grids than the plan's, on phase 1's test states, so these are "
                        "not the plan's numbers.)")
    difference = abs(horizon.optimum - phase2_plan.OPTIMUM)
    agreement = ("matches it (they differ by less than 0.0005)" if difference < 5e-4
                 else f"differs from it by {numbers.significant(difference, 2)}")
    pilot = phase2_plan.PILOT_OPTIMUM
    return found + (f" The plan fixed {numbers.significant(phase2_plan.OPTIMUM)} before any phase-2 run, and this "
                    f"build's {agreement}. On phase 1's test states the same computation gave "
                    f"{numbers.significant(pilot)}; the optimal controller earns {numbers.significant(controller)} "
                    f"there, {numbers.percent(controller / pilot, 1)}% of the best a 100-step episode allows."
                    + (" So the same policy's share reads a little lower against phase 2's optimum than against "
                       "phase 1's controller." if controller < pilot else ""))


def truncation_sentence(expected_value: float, controller: float, bound: float) -> str:
    """The optimal controller's 100-step return ``controller`` read against E[V*(s₀)] (``expected_value``) and
    ``bound`` = γ^H/(1 − γ), the most that stopping after H steps can take off an endless return: a gap
    beyond it needs other causes, the two numbers' different starts and the controller's grid."""
    shortfall = expected_value - controller
    side = "below" if shortfall >= 0 else "above"
    reading = (", more than truncation alone can explain. The two also average over different start states (the "
               "reset distribution, and a sample of test states), and the controller is optimal only up to its grid."
               if abs(shortfall) > bound else ", within what truncation explains.")
    return (f"A 100-step return falls short of the infinite-horizon value by at most γ¹⁰⁰/(1 − γ) = "
            f"{numbers.significant(bound, 2)}, the rewards after the 100th step, each at most 1. Here the "
            f"controller's return lies {numbers.significant(abs(shortfall), 2)} {side} E[V*(s₀)]" + reading)


def stricter_share_sentence(shares: np.ndarray, interval: tuple[float, float]) -> str:
    """The confirmation runs' final scores as shares (n,) of phase 1's test states' 100-step optimum
    (``phase2_plan.PILOT_OPTIMUM``), with the 95% ``interval`` of their mean, read against the plan's target
    share: above, below, or across it. Phase 2's verdict, not this one, is the confirmatory one."""
    low, high = interval
    target = phase2_plan.TARGET_SHARE
    reading = "still lies above" if low > target else "lies below" if high < target else "reaches across"
    return (f"Against the 100-step optimum of these test states, {numbers.plain(phase2_plan.PILOT_OPTIMUM)}, the "
            f"confirmation runs reach {numbers.percent(float(np.mean(shares)), 1)}% "
            f"{numbers.percent_interval(interval, 1)}, an interval that {reading} {numbers.percent(target)}%. Phase 2 "
            "(06) tests the claim again, as planned, on fresh seeds and fresh test states against their own 100-step "
            "optimum: its verdict is the confirmatory one.")


def double_q_gap_sentence(with_double: np.ndarray, without: np.ndarray, interval: tuple[float, float]) -> str:
    """How far the factorial's runs' values exceed what their greedy policies earn (each run's last evaluation,
    a mean over the validation states), with double Q (n,) and without (m,), and the 95% ``interval`` of the
    difference of the two means: double Q lowered the gap only where the interval lies below 0. Exploratory."""
    difference = float(np.mean(with_double) - np.mean(without))
    reading = {-1: "lies below 0: in these runs double Q lowered the overestimate",
               1: "lies above 0: in these runs the gap was larger with double Q",
               0: "contains 0: these runs cannot tell whether double Q lowers it"}[side_of_zero(interval)]
    return (f"With double Q the values exceed what the greedy policy earns by {numbers.plain(np.mean(with_double))} "
            f"on average over {len(with_double)} runs, without it by {numbers.plain(np.mean(without))} over "
            f"{len(without)}. The difference, {numbers.effect(difference, interval)}, {reading}. Exploratory: not "
            "one of the plan's tests.")
