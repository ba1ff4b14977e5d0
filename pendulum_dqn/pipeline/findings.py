"""The findings' prose: generated sentences, each stating a tested verdict or an interval from
``summary.json``."""

from __future__ import annotations

from ..analysis import narration, numbers, phase2_plan
from . import results_page


def _ci(entry: dict, key: str = "ci95", digits: int = 2) -> str:
    return numbers.interval(entry[key], digits)


def _effect(entry: dict) -> str:
    """An estimated effect, signed, and its interval: '+1.20 [0.40, 2.00]'."""
    return f"{numbers.signed(entry['estimate'])} {_ci(entry)}"


SIDE_WORDS = {1: "above 0", -1: "below 0", 0: "containing 0"}
"""An interval's side of 0 (``narration.side_of_zero``), in words."""


def _sided(entry: dict) -> str:
    return SIDE_WORDS[narration.side_of_zero(entry["ci95"])]


def effects_sentence(effects: dict) -> str:
    """What the 2 × 2's effects say, in one generated sentence each (intervals, not verdicts:
    the effects themselves are estimated, and only "replay matters more" is a test)."""
    replay, target, interaction = effects["replay"], effects["target"], effects["interaction"]
    return (f"Replay's main effect is {_effect(replay)} (interval {_sided(replay)}); the target network's is "
            f"{_effect(target)} ({_sided(target)}); their interaction is {_effect(interaction)} "
            f"({_sided(interaction)}).")


def findings(data: dict) -> list[str]:
    """The report's findings in five generated lines: each states a tested verdict or an
    interval, from ``summary.json``'s data."""
    agents, claims = data["agents"], {c["id"]: c for c in data["claims"]}
    standard = agents["standard"]["final_discounted"]
    share = agents["standard"].get("fraction_of_optimum")
    lines = [f"Standard DQN ends at {numbers.plain(standard['mean'])} {_ci(standard)}"
             + (f", {numbers.percent(share['mean'])}% of the optimal controller on the same test states"
                if share else "")
             + f"; \"roughly 13\" {claims['StandardThirteen']['verdict']}."]
    decided = [f"{c['name']} {c['verdict']}" for c in data["claims"] if c["verdict"] != "inconclusive"]
    open_claims = [c["name"] for c in data["claims"] if c["verdict"] == "inconclusive"]
    lines.append(f"After Holm's adjustment {len(decided)} of {len(data['claims'])} course claims are decided "
                 f"({', '.join(decided) or 'none'}); inconclusive: {', '.join(open_claims) or 'none'}.")
    if "ablation" in data:
        effects = data["ablation"]["effects"]
        lines.append(f"Replay's main effect {_effect(effects['replay'])} against the target network's "
                     f"{_effect(effects['target'])}: \"replay matters more\" {claims['ReplayOverTarget']['verdict']}.")
    collapse = data["collapse"]
    lines.append("Runs that collapse (final more than Δ below checkpoint): " + ", ".join(
        f"{v} {collapse[v]['count']}/{collapse[v]['n']}" for v in data["variants"]) + ".")
    if "gap" in data:
        gap = data["gap"]
        helped = [e["label"] + " " + e["verdict"] for e in gap["effects"]
                  if e["score"] == "final" and e["verdict"] != "inconclusive"]
        confirmation = gap["confirmation"]
        lines.append(f"Gap study: on the final score {', '.join(helped) or 'no factor is decided'}; the predicted best "
                     f"({confirmation['label']}) reaches {numbers.percent(confirmation['share'], 1)}% "
                     f"{numbers.percent_interval(confirmation['ci95'], 1)} of the optimum on "
                     f"{len(confirmation['seeds'])} fresh seeds: \"≥ 95%\" {confirmation['verdict']}.")
    return lines


def detectable(claim: dict) -> str:
    """What a claim's design could detect, in words: the smallest margin an equivalence interval lies
    inside, or a one-sided claim's MDE; a bootstrap test (|R| − |T|) has neither."""
    if claim.get("smallest_margin") is not None:
        return f"δ ≥ {numbers.plain(claim['smallest_margin'])}"
    return f"MDE {numbers.plain(claim['mde'])}" if claim.get("mde") is not None else "n/a (bootstrap)"


MECHANISM_WORDS = {"greedy_value": "the greedy value", "td_loss": "the TD loss", "parameter_norm": "the weights' norm",
                   "spin_share": "the share of greedy steps that spin",
                   "train_spin_share": "the share of training steps that spin"}
"""The collapse diagnostics the mechanism sentence reads (analysis.diagnostics.SERIES but the return)."""
CONSISTENT_SHARE = 2 / 3
"""A diagnostic moved *with* the collapses when it moved the same way in at least this share of them."""


def collapse_mechanism_sentence(changes: dict) -> str:
    """Which diagnostics moved with the collapses (``summary.json``'s ``collapse_changes``), by a rule
    written before its numbers were read: the same direction in at least two thirds of the collapses,
    and a median change of that sign larger than over the same windows of the runs that kept their
    policy. A description of runs chosen by their outcome, not a test."""
    moved: dict[str, list[str]] = {"rose": [], "fell": []}
    still, alike = [], []
    for series, words in MECHANISM_WORDS.items():
        fallen, kept = changes[series]["collapsed"], changes[series]["kept"]
        if not fallen["n"]:
            return ""
        up = fallen["rose"] / fallen["n"]
        direction = "rose" if up >= CONSISTENT_SHARE else "fell" if up <= 1 - CONSISTENT_SHARE else None
        sign = 1 if direction == "rose" else -1
        beyond = direction is not None and sign * fallen["median"] > max(0.0, sign * (kept["median"] or 0.0))
        (moved[direction] if beyond else still).append(words)
        kept_share = kept["rose"] / kept["n"] if kept["n"] else 0.0
        if beyond and (kept_share if direction == "rose" else 1 - kept_share) >= CONSISTENT_SHARE:
            alike.append(f"{words} {direction} in {kept['rose'] if direction == 'rose' else kept['n'] - kept['rose']}"
                         f" of the {kept['n']} windows of runs that kept their policy too")

    parts = [f"{narration.listed(items)} {direction} with the collapse" for direction, items in moved.items() if items]
    rule = ("The rule, written before these numbers were read: a diagnostic moves with the collapse when it moves "
            "the same way in at least two thirds of the collapses, by a median change further that way than the runs "
            "that kept their policy moved. By it, ")
    if not parts:
        return rule + f"no diagnostic moved with the collapse ({narration.listed(still)} did not)."
    caveat = f" But {narration.listed(alike)}." if alike else ""
    return rule + "; ".join(parts) + (f"; {narration.listed(still)} did not." if still else ".") + caveat


def overview(summary: dict) -> str:
    """The report notebook's opening, in Markdown: phase 2's five confirmatory lines (or a smoke build's
    note), phase 1's findings under their exploratory label, and the two sentences that say why a level
    of the course cannot hold and why the two phases' shares of the optimum differ."""
    planned = summary["phase2"]["planned"]
    confirmed = ("**What the study found, in five lines** (phase 2, confirmatory: the verdicts of the plan's "
                 "Holm-adjusted tests on fresh seeds; a description is named as one):\n\n"
                 + "\n".join(f"{i}. {line}" for i, line in enumerate(results_page.findings(summary), 1))
                 if planned else
                 "**A smoke build**: phase 2's runs are not the plan's, so it has no confirmatory findings.")
    phase1 = ("**Phase 1's findings** (exploratory: the tests phase 1 planned, decided on the runs that phase 2 "
              "was then planned from; where phase 2 tested the same claim, its verdict above is the one that "
              "stands):\n\n" + "\n".join(f"{i}. {line}" for i, line in enumerate(findings(summary), 1)))
    parts = [confirmed, phase1]
    optimum = summary["optimum"]["optimum"]
    above = {test.arms[0]: test.rule.target for test in phase2_plan.TESTS  # the course's "roughly x"
             if test.family == "course" and len(test.arms) == 1 and test.rule.target > optimum}
    if above:
        parts.append("The level the course gives " + ", ".join(
            f"{arm} (\"roughly {numbers.setting(level)}\")" for arm, level in above.items())
            + f" lies above the 100-step optimum of the test states, {numbers.plain(optimum)}: no policy could "
            "average that level there.")
    if planned:  # the same claim, two verdicts: say why they differ
        parts.append(narration.two_shares_sentence(summary["gap"], summary["phase2"], optimum))
    return "\n\n".join(parts)



PHASE2_OF_EFFECT = {"replay": ("ReplayCritical", "ReplayPreventsCollapse"),
                    "target": ("TargetNoImpact", "NoTargetSimilar")}
"""Phase 2's planned tests of each 2 × 2 effect's component (phase2_plan.TESTS' ids)."""


def lessons(data: dict) -> str:
    """What the ablation says about DQN on this pendulum, in Markdown, from ``summary.json``: per component,
    phase 1's 2 × 2 effect, its split into finding a policy (the checkpoint) and keeping it (final −
    checkpoint), each read by its interval's side of 0, and the collapse counts; then phase 2's planned tests
    of the same component on fresh seeds, where the build has them."""
    effects, parts, collapse = data["ablation"]["effects"], data["ablation"]["decomposition"], data["collapse"]
    tests = {test["id"]: test for test in data.get("phase2", {}).get("tests", [])}

    def split(name: str) -> str:
        found, kept = parts[name]["checkpoint"], parts[name]["kept"]
        return (f"Of that, {_effect(found)} ({_sided(found)}) is in the best policy a run found (its "
                f"checkpoint), and {_effect(kept)} ({_sided(kept)}) in how much of it the run kept to the end.")

    def confirmed(name: str) -> str:
        found = [tests[test_id] for test_id in PHASE2_OF_EFFECT[name] if test_id in tests]
        return (" Phase 2: " + "; ".join(f"“{test['claim']}” **{test['verdict']}**, {numbers.plain(test['measured'])} "
                                          f"{_ci(test)}" for test in found) + ".") if found else ""

    def count(variants: tuple[str, ...]) -> str:
        return f"{sum(collapse[v]['count'] for v in variants)} of {sum(collapse[v]['n'] for v in variants)}"

    replay, target, interaction = effects["replay"], effects["target"], effects["interaction"]
    together = {1: "each helps more when the other is there",
                0: "this study cannot say whether either's effect depends on the other",
                -1: "each helps less when the other is there, so in part they do the same job"}
    return "\n".join([
        "Phase 1's estimates, each read by its interval, then phase 2's planned tests of the same component on "
        "fresh seeds, whose verdicts are the study's:", "",
        f"- **Replay** changes the final score by {_effect(replay)}, an interval {_sided(replay)}, averaged "
        f"over both settings of the target network. {split('replay')} By phase 1's rule (final more than Δ below "
        f"the checkpoint, which also counts a last dip), {count(('no-replay', 'no-replay-no-target'))} runs collapse "
        f"without replay and {count(('standard', 'no-target'))} with it."
        + confirmed("replay"),
        f"- **The target network** changes it by {_effect(target)}, an interval {_sided(target)}. "
        f"{split('target')}" + confirmed("target"),
        f"- **Together**: their interaction is {_effect(interaction)}, an interval {_sided(interaction)}: "
        f"{together[narration.side_of_zero(interaction['ci95'])]}.",
        "" if replay["ci95"][0] <= target["ci95"][1] else "\n" + _why_target_matters_less()])


def _why_target_matters_less() -> str:
    """A candidate reading of a target network that matters less than replay, with the sweep that would test it."""
    from ..agent.config import DQNConfig

    config = DQNConfig()
    return ("In phase 1 replay's interval lies wholly above the target network's. Why the target network matters "
            f"less here is not tested. One candidate: at a learning rate of {numbers.setting(config.learning_rate)}, "
            f"the online network may move little in the {config.target_period} steps between copies, so a target "
            f"copied every step differs little from one copied every {config.target_period}. A sweep of "
            "`target_period` at larger learning rates would test it. `reproduce` does not train one: "
            "`nox -s sweep -- --set target_period=1,100 --set learning_rate=1e-4,1e-3` does, and notebook 08 "
            "reads it.")
