"""``macros.tex``: a ``\\newcommand`` for every number of ``summary.json`` the report quotes, and the
verdicts that moved since the previous release."""

from __future__ import annotations

from ..analysis.plan import PREVIOUS_RELEASE
from ..env.dynamics import PendulumConfig
from .findings import collapse_mechanism_sentence
from .latex import MINUS, format_number, format_p, latex_escape, macro_name
from .machines import CROSS_MACHINE_BUILDS
from .phase2_latex import phase2_macros

RESPONSE_WORDS = {"final": "final score", "best": "checkpoint score", "collapse": "collapse rate"}


def compared_verdicts(data: dict) -> dict[str, str]:
    """This build's verdicts under the keys of :data:`~..analysis.plan.PREVIOUS_RELEASE` that it has."""
    verdicts = {f"claim:{claim['id']}": claim["verdict"] for claim in data.get("claims", [])}
    gap = data.get("gap") or {}
    verdicts.update({f"gap:{e['factor']}:{e['score']}": e["verdict"] for e in gap.get("effects", [])})
    if "confirmation" in gap:
        verdicts["confirmation"] = gap["confirmation"]["verdict"]
    return {key: value for key, value in verdicts.items() if key in PREVIOUS_RELEASE.verdicts}


def moved_verdicts(data: dict) -> list[str]:
    """Each verdict that differs from the previous release's, as "NAME: BEFORE → NOW", a claim by its
    name and a factor by its label with the response, in words."""
    names = {f"claim:{claim['id']}": claim.get("name") or claim["id"] for claim in data.get("claims", [])}
    for effect in (data.get("gap") or {}).get("effects", []):
        label = effect.get("label") or effect["factor"]
        names[f"gap:{effect['factor']}:{effect['score']}"] = f"{label} on the {RESPONSE_WORDS[effect['score']]}"
    moved = []
    for key, verdict in compared_verdicts(data).items():
        before = PREVIOUS_RELEASE.verdicts[key]
        if verdict != before:
            moved.append(rf"{latex_escape(names.get(key, key))}: {before} \textrightarrow{{}} {verdict}")
    return moved


def latex_macros(data: dict, timings: dict | None = None) -> str:
    """``\\newcommand`` for every number of ``summary.json`` the report quotes, and the timings."""
    macros: dict[str, str] = {}
    for agent, entry in data["agents"].items():
        for score, value in entry.items():
            if score == "fraction_of_optimum":
                macros[macro_name(agent, "percent of optimum")] = f"{100 * value['mean']:.0f}"
                macros[macro_name(agent, "percent of optimum low")] = f"{100 * value['ci95'][0]:.0f}"
                macros[macro_name(agent, "percent of optimum high")] = f"{100 * value['ci95'][1]:.0f}"
            elif isinstance(value, dict):
                for part, number in (("mean", value["mean"]), ("std", value["std"]), ("low", value["ci95"][0]),
                                     ("high", value["ci95"][1]), ("iqm", value["iqm"]),
                                     ("iqm low", value["iqm_ci95"][0]), ("iqm high", value["iqm_ci95"][1])):
                    macros[macro_name(agent, score, part)] = format_number(number)
                if "evaluation_se" in value:
                    macros[macro_name(agent, score, "se")] = format_number(value["evaluation_se"], 3)
            else:
                macros[macro_name(agent, score)] = format_number(value)
    evaluation = data["evaluation"]
    macros["EvalStates"] = format_number(evaluation["validation_states"])
    macros["TestStates"] = format_number(evaluation["test_states"])
    macros["TailPercent"] = f"{100 * evaluation['tail_fraction']:.0f}"
    macros["Margin"] = f"{data['thresholds']['margin']:g}"
    macros["CollapseMargin"] = f"{data['thresholds']['collapse_margin']:g}"
    plan = data["plan"]
    macros["PlanCommit"] = (plan["commit"] or "uncommitted")[:12]
    macros["PlanAlpha"] = f"{plan['alpha']:g}"
    macros["TargetPower"] = f"{plan['target_power']:g}"
    macros["DeviationCount"] = format_number(len(data["deviations"]))
    if "q_learning" in data:
        macros["QLearningStepSize"] = f"{data['q_learning']['step_size']:g}"
    if "optimal" in data:
        optimal = data["optimal"]
        by_grid = [format_number(value, 3) for value in optimal["expected_start_value_by_grid"]]
        macros["OptimalExpectedValues"] = ", ".join(by_grid[:-1]) + " and " + by_grid[-1]
        macros["OptimalExpectedValue"] = format_number(optimal["expected_start_value"], 2)
        macros["OptimalGridError"] = format_number(optimal["expected_start_value_grid_error"], 2)
        macros["OptimalOrder"] = format_number(optimal["expected_start_value_order"], 1)
        mantissa, exponent = f"{optimal['quadrature_error']:.1e}".split("e")
        macros["OptimalQuadratureError"] = rf"{mantissa}\times10^{{{int(exponent)}}}"
        macros["OptimalTruncationBound"] = format_number(optimal["truncation_bound"], 3)
        macros["OptimalTestDiscounted"] = format_number(optimal["test_discounted"])
        macros["OptimalTestSe"] = format_number(optimal["test_discounted_se"])
        macros["OptimalTestUndiscounted"] = format_number(optimal["test_undiscounted"])
        macros["OptimalResolutions"] = ", ".join(f"{n}\\texttimes{{}}{n}" for n in optimal["resolutions"])
    claims = data.get("claims", [])
    for claim in claims + data.get("claims_worded", []):
        name = "Claim" + claim["id"]
        macros[name + "Name"] = latex_escape(claim["name"])
        macros[name + "Verdict"] = claim["verdict"]
        macros[name + "VerdictUnadjusted"] = claim["verdict_unadjusted"]
        macros[name + "Measured"] = format_number(claim["measured"])
        macros[name + "Low"], macros[name + "High"] = (format_number(v) for v in claim["ci95"])
        macros[name + "P"] = format_p(claim["p"])
        macros[name + "PHolm"] = format_p(claim["p_holm"])
        macros[name + "SmallestMargin"] = format_number(claim.get("smallest_margin"))
        macros[name + "Mde"] = format_number(claim.get("mde"))
    for claim in data.get("claims_iqm", []):
        name = "ClaimIqm" + claim["id"]
        macros[name + "Verdict"] = claim["verdict"]
        macros[name] = format_number(claim["iqm"])
        macros[name + "Low"], macros[name + "High"] = (format_number(v) for v in claim["ci95"])
    by_id = {claim["id"]: claim for claim in claims}
    moved_by_iqm = [by_id[c["id"]]["name"] + f" ({by_id[c['id']]['verdict']} \\textrightarrow{{}} {c['verdict']})"
                    for c in data.get("claims_iqm", []) if c["verdict"] != by_id[c["id"]]["verdict"]]
    macros["ClaimsMovedByIqm"] = "; ".join(moved_by_iqm) or "none"
    changed = [claim["name"] for claim in claims if claim["verdict"] != claim["verdict_unadjusted"]]
    macros["ClaimsChangedByHolm"] = ", ".join(f"``{name}''" for name in changed) or "none"
    macros["ClaimsChangedByHolmPhrase"] = (f"{len(changed)} claims" if len(changed) > 1 else
                                           "1 claim" if changed else "no claim")
    macros["ClaimsChangedByHolmSentence"] = (
        "Holm's adjustment leaves inconclusive what the raw interval decided for "
        f"{macros['ClaimsChangedByHolmPhrase']}: {macros['ClaimsChangedByHolm']}." if changed
        else "Holm's adjustment changes no claim's verdict.")
    moved = moved_verdicts(data)
    macros["PreviousReleaseCommit"] = PREVIOUS_RELEASE.commit
    macros["VerdictsMoved"] = "; ".join(moved) if moved else "none"
    macros["VerdictsCompared"] = format_number(len(compared_verdicts(data)))
    macros["VerdictsMovedCount"] = format_number(len(moved))
    if "gap" in data and "optimal" in data:  # the confirmation against the expected optimum, E[V*(s0)]
        macros["ConfirmationShareOfExpectedOptimum"] = format_number(
            100 * data["gap"]["confirmation"]["final"] / data["optimal"]["expected_start_value"], 1)
    before = PREVIOUS_RELEASE.confirmation_label
    confirmed = ((data.get("gap") or {}).get("confirmation") or {}).get("label")
    macros["PreviousConfirmationSentence"] = (
        "The configuration the confirmation trains is that release's too." if confirmed in (None, before) else
        f"The factorial's predicted best cell changed with the new bits, from {latex_escape(before)} to "
        f"{latex_escape(confirmed)}, so the confirmation's verdict now is that of another configuration.")
    macros["ClaimsDecided"] = "; ".join(f"``{c['name']}'' {c['verdict']}" for c in claims
                                        if c["verdict"] != "inconclusive") or "none"
    macros["ClaimsOpen"] = ", ".join(f"``{c['name']}''" for c in claims if c["verdict"] == "inconclusive") or "none"
    macros.update(extension_macros(data.get("continuation"), data.get("extension")))
    macros.update(phase2_macros(data))
    for name, entry in data.get("calibration", {}).items():
        macros[macro_name("calibration", name)] = format_number(entry["discounted"])
        if entry["share"] is not None:
            macros[macro_name("calibration", name, "percent")] = format_number(100 * entry["share"], 0)
    for margin, groups in data.get("collapse_robustness", {}).items():
        for group, entry in groups.items():
            macros[macro_name(group, "collapse at", margin.replace(".", " point "))] = format_number(entry["count"])
    for effect, parts in data.get("ablation", {}).get("decomposition", {}).items():
        for part, entry in parts.items():
            name = macro_name("ablation", effect, part)
            macros[name] = format_number(entry["estimate"])
            macros[name + "Low"], macros[name + "High"] = (format_number(v) for v in entry["ci95"])
    effects = data.get("ablation", {}).get("effects", {})
    if "target" in effects:  # the two readings of "matters more" differ only where an effect is negative
        macros["ReplayTargetSignSentence"] = (
            "both main effects are positive here, so it estimates the same as the plan's difference of effects."
            if effects["target"]["estimate"] >= 0 and effects["replay"]["estimate"] >= 0 else
            "an effect is negative here, so the plan's difference of effects does not compare their sizes.")
    for effect, entry in effects.items():
        name = macro_name("ablation", effect, "effect")
        macros[name] = format_number(entry["estimate"])
        macros[name + "Low"], macros[name + "High"] = (format_number(v) for v in entry["ci95"])
        low, high = entry["ci95"]
        macros[name + "Side"] = "lies above 0" if low > 0 else "lies below 0" if high < 0 else "contains 0"
    for variant, entry in data.get("swing_up", {}).items():
        macros[macro_name(variant, "swing up count")] = format_number(entry["count"])
    for group, entry in data.get("collapse", {}).items():
        if group in data["variants"]:
            name = macro_name(group, "collapse")
            macros[name + "Count"] = format_number(entry["count"])
            macros[name + "N"] = format_number(entry["n"])
            macros[name + "Percent"] = f"{100 * entry['rate']:.0f}"
            macros[name + "Low"], macros[name + "High"] = (f"{100 * v:.0f}" for v in entry["ci95"])
    for series, groups in data.get("collapse_changes", {}).items():  # exploratory (analysis.diagnostics)
        for group, entry in groups.items():
            name = macro_name("collapse change", series.replace("_", " "), group)
            macros[name + "N"], macros[name + "Rose"] = format_number(entry["n"]), format_number(entry["rose"])
            macros[name + "Median"] = format_number(entry["median"], 3 if series.endswith("spin_share") else 2)
    for half, entry in data.get("erratic_with_replay", {}).items():  # exploratory
        name = macro_name("erratic with replay", half)
        macros[name] = format_number(entry["mean"])
        macros[name + "Low"], macros[name + "High"] = (format_number(v) for v in entry["ci95"])
    if "collapse_changes" in data:
        macros["CollapseMechanismSentence"] = collapse_mechanism_sentence(data["collapse_changes"])
    for pair, value in data["probability_of_improvement"].items():
        name = macro_name("p improvement", pair.replace(" > ", " over "))
        macros[name] = format_number(value["value"])
        macros[name + "Low"], macros[name + "High"] = (format_number(v) for v in value["ci95"])
    study = data["study"]
    macros["StudyCommit"] = (study.get("commit") or "unknown")[:12]
    macros["StudyWallTimeMinutes"] = format_number((timings or {}).get("training_wall_time_s", float("nan")) / 60, 1)
    macros["StudyThreads"] = format_number(study.get("threads") or 0)
    macros["StudyEngine"] = study.get("engine") or "unrecorded"
    macros["StudyHardware"] = latex_escape("; ".join(study.get("hardware") or ["unrecorded"]))
    macros["CrossMachineSentence"] = latex_escape("; ".join(
        f"{machine}: {what}" for machine, what in CROSS_MACHINE_BUILDS))
    macros["StudyCpus"] = format_number((study.get("machine") or {}).get("cpu_count") or 0)
    for name, version in (study.get("versions") or {}).items():
        macros[macro_name("version", name)] = str(version).replace("+", "{+}")
    config = study.get("config") or {}
    if config:
        macros["StudyEpisodes"] = format_number(config["episodes"])
        macros["StudySteps"] = format_number(config["episodes"] * PendulumConfig().horizon)
        macros["StudyEvalEvery"] = format_number(config["eval_every_episodes"])
    seeds = set(study["seeds"].values())
    macros["StudySeeds"] = format_number(max(seeds)) if len(seeds) == 1 else f"{min(seeds)}--{max(seeds)}"
    lines = ["% Generated by pendulum_dqn.pipeline.macros.latex_macros from summary.json: do not edit.", MINUS]
    lines += [f"\\newcommand{{\\{name}}}{{{value}}}" for name, value in sorted(macros.items())]
    return "\n".join(lines) + "\n"


def _continuation_counts(rows: list[dict]) -> list[tuple[str, int, int, int, int]]:
    """Per continued variant: (variant, collapsed runs that came back, collapsed runs, others that
    fell, others)."""
    counts = []
    for variant in dict.fromkeys(row["variant"] for row in rows):
        fell = [r for r in rows if r["variant"] == variant and r["collapsed"]]
        kept = [r for r in rows if r["variant"] == variant and not r["collapsed"]]
        counts.append((variant, sum(r["recovered"] for r in fell), len(fell),
                       sum(not r["recovered"] for r in kept), len(kept)))
    return counts


def extension_macros(continued: list[dict] | None, extension: dict | None) -> dict[str, str]:
    """The extension's sentences (``ExtensionShort``, ``ExtensionSentence``, ``LongRunSentence``), or,
    without it, ones that name it as not run."""
    if extension is None:
        return {"ExtensionShort": "it was not run for this build.",
                "ExtensionSentence": r"The extension that would answer this (\texttt{nox -s extend}: collapsed runs "
                                     "continued to twice the episodes beside runs that kept their policy) was not run "
                                     "for this build.",
                "LongRunSentence": r"The two cells at twice the episodes that would answer it are part of the same "
                                   r"extension, not run for this build."}
    counts = _continuation_counts(continued)
    parts = [f"{variant}: {back} of {fell} collapsed runs came back, {kept - dropped} of {kept} others kept their "
             "policy" for variant, back, fell, dropped, kept in counts]
    short = "; ".join(f"of {variant}'s continued runs, {back} of {fell} that had collapsed came back and {dropped} of "
                      f"{kept} that had not fell more than $\\Delta$ below their checkpoint"
                      for variant, back, fell, dropped, kept in counts) + "."
    long_parts = []
    for name, entry in extension["long_runs"].items():
        gain = entry["gain"]
        long_parts.append(f"{'the course' if name == 'long-course' else 'the confirmed'} cell's validation score "
                          f"moved by {format_number(gain['mean'])} [{format_number(gain['ci95'][0])}, "
                          f"{format_number(gain['ci95'][1])}] from the end of the first half to the end of the "
                          f"second, its final test score {format_number(entry['final']['mean'])} "
                          f"[{format_number(entry['final']['ci95'][0])}, {format_number(entry['final']['ci95'][1])}]")
    return {"ExtensionShort": short,
            "ExtensionSentence": "Continued to twice the episodes (exploratory; Fig.~\\ref{fig:extension}), "
                                 + "; ".join(parts) + " (a run's final test score within $\\Delta$ of its "
                                 "checkpoint's test score from the first half). The continued runs are each variant's "
                                 "lowest-numbered collapsed seeds and as many of its lowest that had not collapsed, "
                                 "for the three variants the review named; no-replay was not continued.",
            "LongRunSentence": ("At twice the episodes (exploratory), " + "; ".join(long_parts) + ".") if long_parts
            else ""}
