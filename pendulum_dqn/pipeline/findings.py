"""The findings' prose: generated sentences, each stating a tested verdict or an interval from
``summary.json``."""

from __future__ import annotations

from ..analysis import numbers


def _ci(entry: dict, key: str = "ci95", digits: int = 2) -> str:
    return numbers.interval(entry[key], digits)


def _effect(entry: dict) -> str:
    """An estimated effect, signed, and its interval: '+1.20 [0.40, 2.00]'."""
    return f"{numbers.signed(entry['estimate'])} {_ci(entry)}"


def effects_sentence(effects: dict) -> str:
    """What the 2 × 2's effects say, in one generated sentence each (intervals, not verdicts:
    the effects themselves are estimated, and only "replay matters more" is a test)."""
    def side(entry):
        low, high = entry["ci95"]
        return "above 0" if low > 0 else "below 0" if high < 0 else "containing 0"

    replay, target, interaction = effects["replay"], effects["target"], effects["interaction"]
    return (f"Replay's main effect is {_effect(replay)} (interval {side(replay)}); the target network's is "
            f"{_effect(target)} ({side(target)}); their interaction is {_effect(interaction)} ({side(interaction)}).")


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

    def listed(items):
        return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]

    parts = [f"{listed(items)} {direction} with the collapse" for direction, items in moved.items() if items]
    rule = ("By a rule written before these numbers were read (the same direction in at least two thirds of the "
            "collapses, and a median change further that way than the runs that kept their policy moved), ")
    if not parts:
        return rule + f"no diagnostic moved with the collapse ({listed(still)} did not)."
    caveat = f" But {listed(alike)}." if alike else ""
    return rule + "; ".join(parts) + (f"; {listed(still)} did not." if still else ".") + caveat
