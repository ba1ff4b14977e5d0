"""The study's outputs: each agent's figures, summary.json, and the report's LaTeX inputs.

Called by the notebooks, one call per output; everything a reader of the report sees
comes out of here, computed from saved runs and baselines.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path

import numpy as np

from ..agent.config import DQNConfig
from ..analysis import figures
from ..analysis.ablation import ablation_effects, variant_collapse
from ..analysis.claims import decide_claims, verdict_sensitivity
from ..analysis.evaluation import StateGrid
from ..analysis.narration import swing_ups
from ..analysis.plan import COLLAPSE_MARGIN, MARGIN, PREVIOUS_RELEASE, deviations, plan_summary
from ..analysis.statistics import (
    bootstrap_ci,
    probabilities_of_improvement,
    probability_of_improvement,
    summarize,
)
from ..analysis.tables import ROWS, ablation_summaries
from ..analysis.verdicts import CONFIDENCE
from ..analysis.views import Agent
from ..baselines.ceiling import truncation_gap
from ..baselines.results import OptimalResult, optimal_columns
from ..env.dynamics import PendulumConfig
from ..storage.atomic import write_text_atomically
from ..storage.study import TAIL_FRACTION, Study

GRID_RESOLUTION = 101


def agent_figures(agent: Agent, stem: str | Path, *, grid_resolution: int = GRID_RESOLUTION,
                  visitation_episodes: int = 1000) -> dict:
    """Policy, value and visitation maps, the swing-up trajectory and its GIF, as stem-*.{pdf,png,gif};
    with the visitation density (n_thetadot, n_theta) the map draws, for the notebook's sentence."""
    grid = StateGrid.regular(grid_resolution)
    rollout = agent.example_rollout()
    density = agent.visitation(grid, episodes=visitation_episodes)
    stem = Path(stem)
    return {
        "policy": figures.policy_heatmap(agent.torque_map(grid), grid, title=f"{agent.name}: greedy torque",
                                         out=f"{stem}-policy"),
        "value": figures.value_heatmap(agent.value_map(grid), grid, title=f"{agent.name}: V(s)",
                                       out=f"{stem}-value"),
        "density": density,
        "visitation": figures.visitation_heatmap(
            density, grid,
            title=f"{agent.name}: states visited in {visitation_episodes} greedy episodes",
            out=f"{stem}-visitation"),
        "trajectory": figures.trajectory_plot(rollout, title=f"{agent.name}: from hanging down at rest",
                                              out=f"{stem}-trajectory"),
        "animation": figures.pendulum_animation(rollout, f"{stem}-swing.gif", title=agent.name),
    }


def finite(value):
    """``value`` for JSON: NaN and ±inf (a degenerate spread, an unreachable seed count) become None."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [finite(item) for item in value]
    return value


def summary(study: Study, q_learning: Study | None, optimal: OptimalResult | None, gap: dict | None = None) -> dict:
    """Everything the report states, as plain JSON-able numbers (the contract other tools read).

    ``q_learning``: the tabular runs (the baselines' ``q-learning`` study folder), scored as the variants are.
    ``gap``: the gap study's summary (``analysis.gap.gap_summary``, as gap.json holds it), kept
    under ``gap`` with its cells' and confirmation's collapse rates added to ``collapse``.
    """
    keys = {label: f"{score}_{'discounted' if discounted else 'undiscounted'}" for score, discounted, label in ROWS}
    scored = [study] + ([q_learning] if q_learning is not None else [])
    columns = {name: column for source in scored for name, column in ablation_summaries(source).items()}
    if optimal is not None:
        columns["optimal"] = optimal_columns(optimal)
    agents = {}
    for name, column in columns.items():
        entry = {keys[label]: s.to_dict() for label, s in column.items()}
        entry["seeds"] = len(next(iter(column.values())).values)
        agents[name] = entry
    for source in scored:  # the evaluation noise of one run's score, averaged over seeds
        for variant in source.variants:
            for score, discounted, label in ROWS:
                agents[variant][keys[label]]["evaluation_se"] = float(
                    source.evaluation_se(variant, score, discounted=discounted).mean())
    config = study.runs[study.variants[0]][0].spec.config
    result = {"agents": agents, "variants": study.variants,
              "evaluation": {"validation_states": config.n_eval_states, "validation_seed": config.eval_seed,
                             "test_states": config.n_test_states, "test_seed": config.test_seed,
                             "tail_fraction": TAIL_FRACTION, "scores": {keys[label]: label for *_, label in ROWS}},
              "thresholds": {"margin": MARGIN, "confidence": CONFIDENCE, "collapse_margin": COLLAPSE_MARGIN},
              "plan": plan_summary(), "deviations": deviations()}
    if q_learning is not None:
        result["q_learning"] = q_learning.runs[q_learning.variants[0]][0].spec.tabular.to_dict()
    if optimal is not None:
        ceiling = float(optimal.test_discounted_return.mean())
        for entry in agents.values():
            share = summarize(np.asarray(entry["final_discounted"]["values"]) / ceiling)
            entry["fraction_of_optimum"] = {"mean": share.mean, "ci95": [share.ci_low, share.ci_high]}
        extrapolated = optimal.extrapolated()
        result["optimal"] = {
            "expected_start_value": extrapolated.limit if extrapolated else optimal.expected_start_value[-1],
            "expected_start_value_grid_error": extrapolated.error if extrapolated else float("nan"),
            "expected_start_value_order": extrapolated.order if extrapolated else float("nan"),
            "expected_start_value_by_grid": optimal.expected_start_value,
            "quadrature_error": max(optimal.quadrature_error),
            "truncation_gap": truncation_gap(optimal.gamma, PendulumConfig().horizon),
            "test_discounted": ceiling,
            "test_discounted_se": float(optimal.test_discounted_return.std(ddof=1)
                                        / np.sqrt(len(optimal.test_discounted_return))),
            "test_undiscounted": float(optimal.test_return.mean()),
            "test_lookahead_discounted_by_grid": optimal.test_lookahead_discounted,
            "validation_discounted": float(optimal.eval_discounted_return.mean()),
            "resolutions": optimal.resolutions, "refinement_changes": optimal.refinement_changes()}
    result["claims"] = decide_claims(study)
    result["sensitivity"] = verdict_sensitivity(study)
    if {"standard", "no-target", "no-replay", "no-replay-no-target"} <= set(study.variants):
        result["ablation"] = {"effects": ablation_effects(study)}
    result["collapse"] = {variant: variant_collapse(study, variant) for variant in study.variants}
    result["swing_up"] = {}
    for variant in study.variants:  # descriptive: from rest, does each seed's final policy reach upright?
        steps = swing_ups(study, variant)
        reached = [step for step in steps if step is not None]
        result["swing_up"][variant] = {"count": len(reached), "n": len(steps), "steps": steps,
                                       "median_step": float(np.median(reached)) if reached else None}
    if gap is not None:
        result["gap"] = gap
        result["collapse"].update({cell["variant"]: cell["collapse"] for cell in gap["cells"]})
        result["collapse"]["gap-confirmation"] = gap["confirmation"]["collapse"]
    finals = {v: study.scores(v, "final") for v in study.variants}
    result["probability_of_improvement"] = {
        f"{a} > {b}": {"value": probability_of_improvement(finals[a], finals[b]),
                       "ci95": list(bootstrap_ci(probabilities_of_improvement, finals[a], finals[b]))}
        for a in study.variants for b in study.variants if a != b}
    manifest = study.manifest
    # no wall times here: summary.json holds only what the inputs decide (see timing())
    result["study"] = {"seeds": {v: len(study.runs[v]) for v in study.variants},
                       "commit": manifest.get("commit"), "versions": manifest.get("versions"),
                       "machine": manifest.get("machine"), "engine": manifest.get("engine"),
                       "threads": manifest.get("threads"), "config": manifest.get("standard_config")}
    return finite(result)


def timing(study: Study) -> dict:
    """How long training took, as the manifest records it: from the first run sent to the last
    saved (per run, only its batch's time is known, and batches run side by side)."""
    return {"training_wall_time_s": float(study.manifest.get("wall_time_s", float("nan")))}


def write_summary(path: str | Path, data: dict) -> None:
    write_text_atomically(path, json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n")


def macro_name(*parts: str) -> str:
    """'no-replay', 'final_discounted', 'mean' → 'NoReplayFinalDiscountedMean' (letters only)."""
    words = re.split(r"[^A-Za-z0-9]+", " ".join(parts))
    numbers = {"0": "Zero", "1": "One", "2": "Two", "3": "Three", "4": "Four", "5": "Five", "6": "Six",
               "7": "Seven", "8": "Eight", "9": "Nine"}
    name = "".join(w[:1].upper() + w[1:] for w in words if w)
    return "".join(numbers.get(c, c) for c in name)


MINUS = r"\providecommand{\minus}{\ensuremath{-}}"
"""What format_number writes for a negative sign: a minus in text as in math, not a hyphen."""


def format_p(value) -> str:
    """A p-value for the text: three decimals, or '< 0.001'."""
    if value is None:
        return "n/a"
    return "<0.001" if value < 0.001 else f"{value:.3f}"


def format_number(value, digits: int = 2) -> str:
    if isinstance(value, bool):
        raise TypeError("a verdict is a string (analysis.verdicts.VERDICTS), not a bool")
    if isinstance(value, int):
        return f"{value:,}".replace(",", "{,}")
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    text = f"{value:.{digits}f}"
    return r"\minus " + text[1:] if text.startswith("-") else text  # a minus sign in text and math alike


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
    """Each verdict that differs from the previous release's, as "KEY: BEFORE → NOW"."""
    moved = []
    for key, verdict in compared_verdicts(data).items():
        before = PREVIOUS_RELEASE.verdicts[key]
        if verdict != before:
            parts = key.split(":")  # 'claim:ID', 'gap:FACTOR:RESPONSE' or 'confirmation'
            name = parts[1] if len(parts) > 1 else parts[0]
            if len(parts) == 3:  # 'gap:lr:best' → 'lr on the checkpoint score'
                name = f"{name} on the {RESPONSE_WORDS[parts[2]]}"
            moved.append(rf"{name}: {before} \textrightarrow{{}} {verdict}")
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
    macros["CourseMinimalEffect"] = f"{plan['families']['course']['minimal_effect']:g}"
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
        macros["OptimalTruncationGap"] = format_number(optimal["truncation_gap"], 3)
        macros["OptimalTestDiscounted"] = format_number(optimal["test_discounted"])
        macros["OptimalTestSe"] = format_number(optimal["test_discounted_se"])
        macros["OptimalTestUndiscounted"] = format_number(optimal["test_undiscounted"])
        macros["OptimalResolutions"] = ", ".join(f"{n}\\texttimes{{}}{n}" for n in optimal["resolutions"])
    for claim in data.get("claims", []):
        name = "Claim" + claim["id"]
        macros[name + "Verdict"] = claim["verdict"]
        macros[name + "VerdictUnadjusted"] = claim["verdict_unadjusted"]
        macros[name + "Measured"] = format_number(claim["measured"])
        macros[name + "Low"], macros[name + "High"] = (format_number(v) for v in claim["ci95"])
        macros[name + "P"] = format_p(claim["p"])
        macros[name + "PHolm"] = format_p(claim["p_holm"])
        macros[name + "DesignPower"] = format_number(claim.get("design_power"))
        macros[name + "Mde"] = format_number(claim.get("mde"))
    changed = [claim["id"] for claim in data.get("claims", []) if claim["verdict"] != claim["verdict_unadjusted"]]
    macros["ClaimsChangedByHolm"] = ", ".join(rf"\texttt{{{name}}}" for name in changed) or "none"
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
    claims = data.get("claims", [])
    macros["ClaimsDecided"] = "; ".join(rf"\texttt{{{c['id']}}} {c['verdict']}" for c in claims
                                        if c["verdict"] != "inconclusive") or "none"
    macros["ClaimsOpen"] = ", ".join(rf"\texttt{{{c['id']}}}" for c in claims
                                     if c["verdict"] == "inconclusive") or "none"
    for effect, entry in data.get("ablation", {}).get("effects", {}).items():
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
    for pair, value in data["probability_of_improvement"].items():
        name = macro_name("p improvement", pair.replace(" > ", " over "))
        macros[name] = format_number(value["value"])
        macros[name + "Low"], macros[name + "High"] = (format_number(v) for v in value["ci95"])
    study = data["study"]
    macros["StudyCommit"] = (study.get("commit") or "unknown")[:12]
    macros["StudyWallTimeMinutes"] = format_number((timings or {}).get("training_wall_time_s", float("nan")) / 60, 1)
    macros["StudyThreads"] = format_number(study.get("threads") or 0)
    macros["StudyEngine"] = study.get("engine") or "unrecorded"
    for name, version in (study.get("versions") or {}).items():
        macros[macro_name("version", name)] = str(version).replace("+", "{+}")
    config = study.get("config") or {}
    if config:
        macros["StudyEpisodes"] = format_number(config["episodes"])
        macros["StudySteps"] = format_number(config["episodes"] * PendulumConfig().horizon)
        macros["StudyEvalEvery"] = format_number(config["eval_every_episodes"])
    seeds = set(study["seeds"].values())
    macros["StudySeeds"] = format_number(max(seeds)) if len(seeds) == 1 else f"{min(seeds)}--{max(seeds)}"
    lines = ["% Generated by pendulum_dqn.pipeline.report.latex_macros from summary.json: do not edit.", MINUS]
    lines += [f"\\newcommand{{\\{name}}}{{{value}}}" for name, value in sorted(macros.items())]
    return "\n".join(lines) + "\n"


def claims_table_latex(claims: list[dict]) -> str:
    """The seed's claims: test, measurement and interval, raw and Holm-adjusted p, the verdict
    before and after the adjustment, the design power and the MDE."""
    lines = [r"\begin{tabular}{p{0.25\textwidth}p{0.15\textwidth}rrrllrr}", r"\toprule",
             r"claim & test & measured [95\% CI] & $p$ & $p_\mathrm{Holm}$ & unadjusted & \textbf{verdict} "
             r"& power & MDE \\", r"\midrule"]
    for claim in claims:
        low, high = (format_number(v) for v in claim["ci95"])
        lines.append(rf"\raggedright {latex_escape(claim['claim'])} & \raggedright {latex_escape(claim['test'])} & "
                     rf"${format_number(claim['measured'])}$ \scriptsize $[{low}, {high}]$ & "
                     rf"{format_p(claim['p'])} & {format_p(claim['p_holm'])} & {claim['verdict_unadjusted']} & "
                     rf"\textbf{{{claim['verdict']}}} & {format_number(claim.get('design_power'))} & "
                     rf"{format_number(claim.get('mde'))} \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def sensitivity_table_latex(rows: list[dict]) -> str:
    """Each claim's Holm-adjusted verdict at every δ of the plan's sensitivity list (final score)
    and for every score (the plan's δ)."""
    margins, scores = list(rows[0]["margins"]), list(rows[0]["scores"])
    short = {"holds": "holds", "does not hold": "fails", "inconclusive": "--"}
    score_names = {"final": "final", "best": "checkpoint", "tail": "last 10\\%"}
    lines = [r"\begin{tabular}{l" + "c" * (len(margins) + len(scores)) + "}", r"\toprule",
             " & " + rf"\multicolumn{{{len(margins)}}}{{c}}{{$\delta$ (final score)}} & "
             + rf"\multicolumn{{{len(scores)}}}{{c}}{{score ($\delta = 1$)}} \\",
             "claim & " + " & ".join(margins) + " & " + " & ".join(score_names.get(s, s) for s in scores) + r" \\",
             r"\midrule"]
    for row in rows:
        cells = [short[row["margins"][m]] for m in margins] + [short[row["scores"][s]] for s in scores]
        lines.append(rf"\texttt{{{row['id']}}} & " + " & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def plan_table_latex(plan: dict) -> str:
    """The analysis plan's families: what each tests, how, and the effect its power is computed at."""
    lines = [r"\begin{tabular}{lp{0.3\textwidth}p{0.3\textwidth}rp{0.16\textwidth}}", r"\toprule",
             r"family & tests & method & $m$ & power at \\", r"\midrule"]
    for name, family in plan["families"].items():
        lines.append(rf"\texttt{{{name}}} & \raggedright {latex_escape(family['what'])} & "
                     rf"\raggedright {latex_escape(family['method'])} & {len(family['tests'])} & "
                     rf"\raggedright\arraybackslash {latex_escape(family['minimal_effect_text'])} \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def deviations_latex(deviations: list[dict]) -> str:
    """The plan's deviations as a numbered list: what changed, when, and why."""
    lines = [r"\begin{enumerate}\setlength{\itemsep}{0pt}"]
    lines += [rf"\item {latex_escape(d['what'])} \emph{{When:}} {latex_escape(d['when'])}. "
              rf"\emph{{Why:}} {latex_escape(d['why'])}" for d in deviations]
    lines.append(r"\end{enumerate}")
    return "\n".join(lines) + "\n"


LATEX_REPLACEMENTS = {"\\": r"\textbackslash{}", "_": r"\_", "%": r"\%", "&": r"\&", "#": r"\#", "$": r"\$",
                      "^": r"\^{}", "θ̇": r"$\dot\theta$", "θ": r"$\theta$", "γ": r"$\gamma$", "ε": r"$\varepsilon$",
                      "τ": r"$\tau$", "π": r"$\pi$", "α": r"$\alpha$", "β": r"$\beta$", "δ": r"$\delta$",
                      "σ": r"$\sigma$", "Δ": r"$\Delta$", "√": r"$\surd$",
                      "·": r"$\cdot$", "≥": r"$\geq$", "≤": r"$\leq$", "→": r"$\to$", "±": r"$\pm$",
                      "×": r"$\times$", "–": "--", "—": "---", "−": "$-$",
                      "“": "``", "”": "''", "’": "'"}


def latex_escape(text: str) -> str:
    """``text`` for pdflatex: specials escaped, the Greek and symbols of the docstrings in math mode."""
    text = re.sub(r"``([^`]+)``", r"\1", text)  # reST literals read as plain words here
    pattern = "|".join(re.escape(key) for key in sorted(LATEX_REPLACEMENTS, key=len, reverse=True))
    escaped = re.sub(pattern, lambda match: LATEX_REPLACEMENTS[match.group(0)], text)
    leftover = sorted({c for c in escaped if ord(c) > 127})
    if leftover:
        raise ValueError(f"no LaTeX for {leftover} in {text!r}: add them to LATEX_REPLACEMENTS")
    return escaped


def hyperparameter_table_latex(config: DQNConfig) -> str:
    """The config's fields and values, one line each (their sources are the config's docstrings,
    which the notebooks and the README quote)."""
    lines = [r"\begin{tabular}{lr}", r"\toprule", r"field & value \\", r"\midrule"]
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        text = f"{value:g}" if isinstance(value, float) else str(value)
        lines.append(rf"\texttt{{{field.name.replace('_', chr(92) + '_')}}} & \texttt{{{text}}} \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def _ci(entry: dict, key: str = "ci95", digits: int = 2) -> str:
    low, high = entry[key]
    return f"[{low:.{digits}f}, {high:.{digits}f}]"


def effects_sentence(effects: dict) -> str:
    """What the 2 × 2's effects say, in one generated sentence each (intervals, not verdicts:
    the effects themselves are estimated, and only "replay matters more" is a test)."""
    def side(entry):
        low, high = entry["ci95"]
        return "above 0" if low > 0 else "below 0" if high < 0 else "containing 0"

    replay, target, interaction = effects["replay"], effects["target"], effects["interaction"]
    return (f"Replay's main effect is {replay['estimate']:+.2f} {_ci(replay)} (interval {side(replay)}); the target "
            f"network's is {target['estimate']:+.2f} {_ci(target)} ({side(target)}); their interaction is "
            f"{interaction['estimate']:+.2f} {_ci(interaction)} ({side(interaction)}).")


def findings(data: dict) -> list[str]:
    """The report's findings in five generated lines: each states a tested verdict or an
    interval, from ``summary.json``'s data."""
    agents, claims = data["agents"], {c["id"]: c for c in data["claims"]}
    standard = agents["standard"]["final_discounted"]
    share = agents["standard"].get("fraction_of_optimum")
    lines = [f"Standard DQN ends at {standard['mean']:.2f} {_ci(standard)}"
             + (f", {100 * share['mean']:.0f}% of the optimal controller on the same test states" if share else "")
             + f"; \"roughly 13\" {claims['StandardThirteen']['verdict']}."]
    decided = [f"{c['id']} {c['verdict']}" for c in data["claims"] if c["verdict"] != "inconclusive"]
    open_claims = [c["id"] for c in data["claims"] if c["verdict"] == "inconclusive"]
    lines.append(f"After Holm's adjustment {len(decided)} of {len(data['claims'])} course claims are decided "
                 f"({', '.join(decided) or 'none'}); inconclusive: {', '.join(open_claims) or 'none'}.")
    if "ablation" in data:
        effects = data["ablation"]["effects"]
        lines.append(f"Replay's main effect {effects['replay']['estimate']:+.2f} {_ci(effects['replay'])} against the "
                     f"target network's {effects['target']['estimate']:+.2f} {_ci(effects['target'])}: \"replay "
                     f"matters more\" {claims['ReplayOverTarget']['verdict']}.")
    collapse = data["collapse"]
    lines.append("Runs that collapse (final more than Δ below checkpoint): " + ", ".join(
        f"{v} {collapse[v]['count']}/{collapse[v]['n']}" for v in data["variants"]) + ".")
    if "gap" in data:
        gap = data["gap"]
        helped = [e["label"] + " " + e["verdict"] for e in gap["effects"]
                  if e["score"] == "final" and e["verdict"] != "inconclusive"]
        confirmation = gap["confirmation"]
        lines.append(f"Gap study: on the final score {', '.join(helped) or 'no factor is decided'}; the predicted best "
                     f"({confirmation['label']}) reaches {100 * confirmation['share']:.1f}% "
                     f"{_ci({'ci95': [100 * v for v in confirmation['ci95']]}, digits=1)} of the optimum on "
                     f"{len(confirmation['seeds'])} fresh seeds: \"≥ 95%\" {confirmation['verdict']}.")
    return lines
