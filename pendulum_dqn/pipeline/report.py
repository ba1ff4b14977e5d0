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

from ..agent.config import DQNConfig, field_docs
from ..analysis import figures
from ..analysis.evaluation import StateGrid
from ..analysis.statistics import bootstrap_mean_ci, probability_of_improvement
from ..analysis.tables import ROWS, ablation_summaries
from ..analysis.views import Agent
from ..baselines.q_learning import QLearningConfig, QLearningResult
from ..baselines.results import OptimalResult, optimal_columns, q_learning_columns
from ..env.dynamics import PendulumConfig
from ..storage.atomic import write_text_atomically
from ..storage.study import Study

GRID_RESOLUTION = 101
SEED_CLAIMS = {"standard": ("StandardThirteen", 13.0), "no-replay": ("NoReplayEleven", 11.0),
               "no-target": ("NoTargetTen", 10.0)}
"""The seed report's "stabilises to roughly" final discounted returns (the report's section "The original claims")."""
ROUGHLY = 1.0
"""A claim of "roughly x" holds if the 95% CI of the mean meets [x - 1, x + 1]."""
SIMILAR = (0.25, 0.75)
"""Two variants are "similar" if the probability of improvement lies in this range."""


def agent_figures(agent: Agent, stem: str | Path, *, grid_resolution: int = GRID_RESOLUTION,
                  visitation_episodes: int = 1000) -> dict:
    """Policy, value and visitation maps, the swing-up trajectory and its GIF, as stem-*.{pdf,png,gif}."""
    grid = StateGrid.regular(grid_resolution)
    rollout = agent.example_rollout()
    stem = Path(stem)
    return {
        "policy": figures.policy_heatmap(agent.torque_map(grid), grid, title=f"{agent.name}: greedy torque",
                                         out=f"{stem}-policy"),
        "value": figures.value_heatmap(agent.value_map(grid), grid, title=f"{agent.name}: V(s)",
                                       out=f"{stem}-value"),
        "visitation": figures.visitation_heatmap(
            agent.visitation(grid, episodes=visitation_episodes), grid,
            title=f"{agent.name}: states visited in {visitation_episodes} greedy episodes",
            out=f"{stem}-visitation"),
        "trajectory": figures.trajectory_plot(rollout, title=f"{agent.name}: from hanging down at rest",
                                              out=f"{stem}-trajectory"),
        "animation": figures.pendulum_animation(rollout, f"{stem}-swing.gif", title=agent.name),
    }


def claims(study: Study, optimum_discounted: float) -> list[dict]:
    """Each of the seed's claims (the report's section "The original claims") with the measurement that decides it."""
    final = {v: study.final_scores(v, discounted=True) for v in study.variants}
    results = []
    for variant, (claim_id, claimed) in SEED_CLAIMS.items():
        if variant not in final:
            continue
        low, high = bootstrap_mean_ci(final[variant])
        results.append({"id": claim_id, "claim": f"{variant}: final discounted return roughly {claimed:g}",
                        "measured": float(final[variant].mean()), "ci95": [float(low), float(high)],
                        "holds": bool(high >= claimed - ROUGHLY and low <= claimed + ROUGHLY),
                        "note": f"the optimum is {optimum_discounted:.2f}" if claimed > optimum_discounted else ""})
    if {"standard", "no-target"} <= set(final):
        p = probability_of_improvement(final["standard"], final["no-target"])
        results.append({"id": "NoTargetSimilar", "claim": "no-target is similar to standard", "measured": p,
                        "holds": bool(SIMILAR[0] <= p <= SIMILAR[1]),
                        "note": "probability that a standard seed beats a no-target seed"})
    if {"standard", "no-target", "no-replay", "no-replay-no-target"} <= set(final):
        # how much the greedy score moves between successive evaluations of one run,
        # over the second half of training
        def volatility(variant):
            curve = study.eval_curve(variant, discounted=True)
            return np.abs(np.diff(curve[:, curve.shape[1] // 2:], axis=1)).mean(1)

        p_with_replay = probability_of_improvement(volatility("no-target"), volatility("standard"))
        p_without_replay = probability_of_improvement(volatility("no-replay-no-target"), volatility("no-replay"))
        results.append({"id": "TargetErratic", "claim": "without the target network training is more erratic",
                        "measured": [p_with_replay, p_without_replay],
                        "holds": bool(p_with_replay > 0.5 and p_without_replay > 0.5),
                        "note": "probability that a run without the target moves more between evaluations "
                                "than one with it, with replay and without"})
        # common random numbers: seed s of every variant shares its streams, so compare per seed
        drop_replay = final["standard"] - final["no-replay"]
        drop_target = final["standard"] - final["no-target"]
        low, high = bootstrap_mean_ci(drop_replay - drop_target)
        results.append({"id": "ReplayOverTarget",
                        "claim": "experience replay matters more than the target network",
                        "measured": float((drop_replay - drop_target).mean()), "ci95": [float(low), float(high)],
                        "holds": bool(low > 0),
                        "note": "mean over seeds of (loss from removing replay) - (loss from removing the target)"})
    return results


def summary(study: Study, q_learning: QLearningResult | None, optimal: OptimalResult | None,
            q_config: QLearningConfig = QLearningConfig()) -> dict:
    """Everything the report states, as plain JSON-able numbers."""
    keys = {label: f"{which}_{'discounted' if discounted else 'undiscounted'}" for which, discounted, label in ROWS}
    columns = ablation_summaries(study)
    if q_learning is not None:
        columns["q-learning"] = q_learning_columns(q_learning)
    if optimal is not None:
        columns["optimal"] = optimal_columns(optimal)
    agents = {}
    for name, column in columns.items():
        entry = {keys[label]: s.to_dict() for label, s in column.items()}
        entry["seeds"] = len(next(iter(column.values())).values)
        agents[name] = entry
    n_states = study.runs[study.variants[0]][0].eval_return.shape[-1]
    result = {"agents": agents, "eval_states": int(n_states), "variants": study.variants,
              "thresholds": {"roughly": ROUGHLY, "similar": list(SIMILAR)}}
    if q_learning is not None:
        result["q_learning"] = {"step_size": q_config.step_size, "grid": dataclasses.asdict(q_config.grid)}
    if optimal is not None:
        ceiling = agents["optimal"]["final_discounted"]["mean"]
        for entry in agents.values():
            entry["fraction_of_optimum"] = entry["final_discounted"]["mean"] / ceiling
        result["optimal"] = {"resolutions": optimal.resolutions, "mean_start_value": optimal.mean_start_value,
                             "refinement_changes": optimal.refinement_changes(),
                             "lookahead_discounted": optimal.lookahead_discounted,
                             "lookahead_undiscounted": optimal.lookahead_undiscounted}
        result["claims"] = claims(study, ceiling)
    finals = {v: study.final_scores(v, discounted=True) for v in study.variants}
    result["probability_of_improvement"] = {f"{a} > {b}": probability_of_improvement(finals[a], finals[b])
                                            for a in study.variants for b in study.variants if a != b}
    manifest = study.manifest
    # no wall times here: summary.json holds only what the inputs decide (see timing())
    result["study"] = {"commit": manifest.get("commit"), "versions": manifest.get("versions"),
                       "machine": manifest.get("machine"), "engine": manifest.get("engine"),
                       "threads": manifest.get("threads"), "config": manifest.get("standard_config")}
    return result


def timing(study: Study) -> dict:
    """How long training took: the slowest batch's wall time (batches run side by side)."""
    times = [run.wall_time_s for runs in study.runs.values() for run in runs if math.isfinite(run.wall_time_s)]
    return {"training_wall_time_s": max(times) if times else float("nan")}


def write_summary(path: str | Path, data: dict) -> None:
    write_text_atomically(path, json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n")


def macro_name(*parts: str) -> str:
    """'no-replay', 'final_discounted', 'mean' → 'NoReplayFinalDiscountedMean' (letters only)."""
    words = re.split(r"[^A-Za-z0-9]+", " ".join(parts))
    numbers = {"0": "Zero", "1": "One", "2": "Two", "3": "Three", "4": "Four", "5": "Five", "6": "Six",
               "7": "Seven", "8": "Eight", "9": "Nine"}
    name = "".join(w[:1].upper() + w[1:] for w in words if w)
    return "".join(numbers.get(c, c) for c in name)


def format_number(value, digits: int = 2) -> str:
    if isinstance(value, bool):
        return "holds" if value else "does not hold"
    if isinstance(value, int):
        return f"{value:,}".replace(",", "{,}")
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}f}"


def latex_macros(data: dict, timings: dict | None = None) -> str:
    """``\\newcommand`` for every number of ``summary.json`` the report quotes, and the timings."""
    macros: dict[str, str] = {}
    for agent, entry in data["agents"].items():
        for score, value in entry.items():
            if isinstance(value, dict):
                macros[macro_name(agent, score, "mean")] = format_number(value["mean"])
                macros[macro_name(agent, score, "std")] = format_number(value["std"])
                macros[macro_name(agent, score, "low")] = format_number(value["ci95"][0])
                macros[macro_name(agent, score, "high")] = format_number(value["ci95"][1])
                macros[macro_name(agent, score, "iqm")] = format_number(value["iqm"])
            elif score == "fraction_of_optimum":
                macros[macro_name(agent, "percent of optimum")] = f"{100 * value:.0f}"
            else:
                macros[macro_name(agent, score)] = format_number(value)
    macros["EvalStates"] = format_number(data["eval_states"])
    macros["Roughly"] = f"{data['thresholds']['roughly']:g}"
    macros["SimilarLow"], macros["SimilarHigh"] = (f"{v:g}" for v in data["thresholds"]["similar"])
    if "q_learning" in data:
        macros["QLearningStepSize"] = f"{data['q_learning']['step_size']:g}"
    if "optimal" in data:
        optimal = data["optimal"]
        for n, value, disc in zip(optimal["resolutions"], optimal["mean_start_value"], optimal["lookahead_discounted"]):
            macros[macro_name("optimal value grid", str(n))] = format_number(value, 3)
            macros[macro_name("optimal lookahead grid", str(n))] = format_number(disc, 3)
        macros["OptimalRefinementChanges"] = ", ".join(format_number(c, 3) for c in optimal["refinement_changes"])
        macros["OptimalResolutions"] = ", ".join(f"{n}\\texttimes{{}}{n}" for n in optimal["resolutions"])
        macros["OptimalFinestGrid"] = str(optimal["resolutions"][-1])
    for claim in data.get("claims", []):
        name = "Claim" + claim["id"]
        macros[name + "Verdict"] = format_number(claim["holds"])
        measured = claim["measured"]
        if isinstance(measured, list):
            for part, value in zip(("A", "B"), measured):
                macros[name + "Measured" + part] = format_number(value)
        else:
            macros[name + "Measured"] = format_number(measured)
        if "ci95" in claim:
            macros[name + "Low"] = format_number(claim["ci95"][0])
            macros[name + "High"] = format_number(claim["ci95"][1])
    for pair, value in data["probability_of_improvement"].items():
        macros[macro_name("p improvement", pair.replace(" > ", " over "))] = format_number(value)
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
    seeds = {entry.get("seeds") for name, entry in data["agents"].items() if name in data["variants"]}
    macros["StudySeeds"] = format_number(max(seeds))
    lines = ["% Generated by pendulum_dqn.pipeline.report.latex_macros from summary.json: do not edit."]
    lines += [f"\\newcommand{{\\{name}}}{{{value}}}" for name, value in sorted(macros.items())]
    return "\n".join(lines) + "\n"


LATEX_REPLACEMENTS = {"\\": r"\textbackslash{}", "_": r"\_", "%": r"\%", "&": r"\&", "#": r"\#", "$": r"\$",
                      "^": r"\^{}", "θ̇": r"$\dot\theta$", "θ": r"$\theta$", "γ": r"$\gamma$", "ε": r"$\varepsilon$",
                      "τ": r"$\tau$", "π": r"$\pi$", "α": r"$\alpha$", "·": r"$\cdot$", "≥": r"$\geq$",
                      "≤": r"$\leq$", "→": r"$\to$", "±": r"$\pm$", "×": r"$\times$", "–": "--", "—": "---",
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
    """The config's fields, values and sources, from the dataclass and its docstrings."""
    docs = field_docs(DQNConfig)
    lines = [r"\begin{tabular}{lrp{0.52\columnwidth}}", r"\toprule", r"field & value & source \\", r"\midrule"]
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        text = f"{value:g}" if isinstance(value, float) else str(value)
        source = latex_escape(docs.get(field.name, ""))
        lines.append(rf"\texttt{{{field.name.replace('_', chr(92) + '_')}}} & {text} & \footnotesize {source} \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"
