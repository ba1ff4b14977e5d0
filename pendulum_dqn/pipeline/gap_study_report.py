"""The gap study's outputs for the report: its effects table and the macros of every number it quotes.

Read from :func:`pendulum_dqn.analysis.gap_study.gap_summary` (``gap.json``), so the "Beyond the
course" section states nothing that is not computed from the saved runs.
"""

from __future__ import annotations

from .latex import MINUS, format_number, format_p, latex_escape, macro_name

RESPONSE_NAMES = {"final": "final score", "best": "checkpoint score", "collapse": "collapse rate"}


def _interval(low: float, high: float, digits: int = 2) -> str:
    return rf"\scriptsize $[{format_number(low, digits)}, {format_number(high, digits)}]$"


def gap_effects_table_latex(summary: dict) -> str:
    """Per factor: its main effect on each response with the 95% interval, the raw and
    Holm-adjusted p-values, and the adjusted verdict."""
    responses = list(dict.fromkeys(entry["score"] for entry in summary["effects"]))
    lines = [r"\begin{tabular}{l" + "rrrl" * len(responses) + "}", r"\toprule",
             " & " + " & ".join(rf"\multicolumn{{4}}{{c}}{{{RESPONSE_NAMES[r]}}}" for r in responses) + r" \\",
             "factor" + r" & effect [95\% CI] & $p$ & $p_\mathrm{Holm}$ & verdict" * len(responses) + r" \\",
             r"\midrule"]
    factors = list(dict.fromkeys(entry["factor"] for entry in summary["effects"]))
    for factor in factors:
        cells = []
        for response in responses:
            entry = next(e for e in summary["effects"] if e["factor"] == factor and e["score"] == response)
            cells += [rf"${format_number(entry['estimate'])}$ {_interval(*entry['ci95'])}", format_p(entry["p"]),
                      format_p(entry["p_holm"]), entry["verdict"]]
        label = next(e["label"] for e in summary["effects"] if e["factor"] == factor)
        lines.append(latex_escape(label) + " & " + " & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def gap_macros(summary: dict) -> str:
    """``\\newcommand`` for every number of the gap study the report's text quotes."""
    design, confirmation = summary["design"], summary["confirmation"]
    macros = {"GapRuns": format_number(design["runs"]), "GapCells": format_number(len(design["cells"])),
              "GapPerCell": format_number(design["seeds_per_cell"]),
              "GapPerLevel": format_number(design["runs"] // 2),
              "GapResolution": {3: "III", 4: "IV", 5: "V"}.get(design["resolution"], str(design["resolution"])),
              "GapGenerators": ", ".join(f"{f} = {w}" for f, w in design["generators"].items()),
              "GapDefiningRelation": " = ".join(["I", *design["defining_relation"]]),
              "GapChains": "; ".join(" = ".join(chain) for chain in design["aliases"]["two_factor_chains"]),
              "GapFirstSeed": format_number(min(min(c["seeds"]) for c in design["cells"])),
              "GapLastSeed": format_number(max(max(c["seeds"]) for c in design["cells"])),
              "GapTargetPercent": f"{100 * summary['target_share']:.0f}",
              "GapCeiling": format_number(summary["ceiling"]),
              "GapPredictedBest": latex_escape(summary["predicted_best"]["label"])}
    for entry in summary["effects"]:
        name = macro_name("gap", entry["factor"], entry["score"])  # e.g. 'GapHuberFinal'
        macros[name] = format_number(entry["estimate"])
        macros[name + "Low"], macros[name + "High"] = (format_number(v) for v in entry["ci95"])
        macros[name + "P"], macros[name + "PHolm"] = format_p(entry["p"]), format_p(entry["p_holm"])
        macros[name + "Verdict"] = entry["verdict"]
    for response, power in summary["power"].items():
        name = macro_name("gap power", response)
        macros[name] = format_number(power["design_power"])
        macros[name + "Mde"] = format_number(power["mde"])
        macros[name + "Effect"] = f"{power['effect']:g}"
        macros[name + "PilotSpread"] = format_number(power["pilot"].get("sd", power["pilot"].get("rate")))
    for response in RESPONSE_NAMES:
        decided = [latex_escape(e["label"]) + f" ({e['verdict']})" for e in summary["effects"]
                   if e["score"] == response and e["verdict"] != "inconclusive"]
        macros[macro_name("gap decided", response)] = ", ".join(decided) or "none"
    top = max(summary["interactions"], key=lambda entry: abs(entry["estimate"]))
    macros["GapTopInteraction"] = latex_escape(" = ".join(top["names"]))
    macros["GapTopInteractionEstimate"] = format_number(top["estimate"])
    macros["GapTopInteractionLow"], macros["GapTopInteractionHigh"] = (format_number(v) for v in top["ci95"])
    pilot = summary["power"]["collapse"]["pilot"]
    macros["GapPilotCollapsed"] = format_number(pilot["count"])
    macros["GapPilotRuns"] = format_number(len(pilot["seeds"]))
    cells = summary["cells"]
    course = next(cell for cell in cells if not any(v > 0 for v in cell["levels"]))
    macros["GapCourseCellShare"] = format_number(100 * course["final_share"], 1)
    macros["GapCollapsedRuns"] = format_number(sum(cell["collapse"]["count"] for cell in cells))
    best_cell = max(cells, key=lambda cell: cell["final"])
    macros["GapBestCell"] = latex_escape(best_cell["label"])
    macros["GapBestCellShare"] = format_number(100 * best_cell["final_share"], 1)
    macros["GapConfirmLabel"] = latex_escape(confirmation["label"])
    macros["GapConfirmSeeds"] = format_number(len(confirmation["seeds"]))
    macros["GapConfirmSeedList"] = f"{confirmation['seeds'][0]}--{confirmation['seeds'][-1]}"
    macros["GapConfirmFinal"] = format_number(confirmation["final"])
    macros["GapConfirmShare"] = format_number(100 * confirmation["share"], 1)
    macros["GapConfirmShareLow"], macros["GapConfirmShareHigh"] = (
        format_number(100 * v, 1) for v in confirmation["ci95"])
    macros["GapConfirmP"] = format_p(confirmation["p"])
    relation = "<" if confirmation["p"] < 0.001 else "="  # format_p writes '<0.001' for the smallest
    macros["GapConfirmPText"] = f"$p {relation} {format_p(confirmation['p']).lstrip('<')}$"
    macros["GapConfirmVerdict"] = confirmation["verdict"]
    macros["GapConfirmDesignPower"] = format_number(confirmation["design_power"])
    macros["GapConfirmMde"] = format_number(100 * confirmation["mde"], 1)
    macros["GapConfirmMinimalEffect"] = format_number(100 * confirmation["minimal_effect"], 0)
    macros["GapConfirmCollapsed"] = format_number(confirmation["collapse"]["count"])
    macros.update(robustness_macros(summary))
    lines = ["% Generated by pendulum_dqn.pipeline.gap_study_report.gap_macros from gap.json: do not edit.", MINUS]
    lines += [f"\\newcommand{{\\{name}}}{{{value}}}" for name, value in sorted(macros.items())]
    return "\n".join(lines) + "\n"


def robustness_macros(summary: dict) -> dict[str, str]:
    """The gap study's declared robustness checks and exploratory numbers: least squares with the
    pooled t beside the bootstrap, the MDE the design had, and the confirmed cell's prediction."""
    macros = {}
    for response, entries in summary.get("least_squares", {}).items():
        decided = [latex_escape(e["label"]) + f" ({e['verdict']})" for e in entries if e["verdict"] != "inconclusive"]
        macros[macro_name("gap ols decided", response)] = ", ".join(decided) or "none"
        macros[macro_name("gap ols mde", response)] = format_number(entries[0]["mde"])
        macros[macro_name("gap ols se", response)] = format_number(entries[0]["se"])
        # the pooled within-cell standard deviation behind it: se = 2s/√N for a balanced ±1 design
        macros[macro_name("gap ols sd", response)] = format_number(
            entries[0]["se"] * summary["design"]["runs"] ** 0.5 / 2)
        macros["GapOlsDf"] = format_number(entries[0]["df"])
        bootstrap = {e["factor"]: e["verdict"] for e in summary["effects"] if e["score"] == response}
        moved = [latex_escape(e["label"]) for e in entries if e["verdict"] != bootstrap[e["factor"]]]
        macros[macro_name("gap ols differs", response)] = ", ".join(moved) or "none"
    levels = summary["predicted_best"]["levels"]
    verdicts = {e["factor"]: (e["label"], e["verdict"]) for e in summary["effects"] if e["score"] == "final"}
    undecided = [latex_escape(label) for factor, level in zip(verdicts, levels)
                 for label, verdict in [verdicts[factor]] if level > 0 and verdict == "inconclusive"]
    macros["GapConfirmUndecidedFactors"] = ", ".join(undecided) or "none"
    in_fraction = next((cell for cell in summary["cells"] if cell["levels"] == levels), None)
    macros["GapConfirmFractionSentence"] = (
        f"The cell is one of the fraction's, whose three runs scored {format_number(in_fraction['final'])}: the "
        "confirmation replicates it on new seeds, and" if in_fraction is not None else
        "The cell lies outside the fraction:")
    prediction = summary.get("confirmation_prediction")
    if prediction:
        predicted = prediction["predicted_final"]
        macros["GapConfirmPredicted"] = format_number(predicted["prediction"])
        macros["GapConfirmPredictedLow"], macros["GapConfirmPredictedHigh"] = (
            format_number(v) for v in predicted["ci95"])
        share = prediction.get("share_joint_bootstrap") or {"ci95": [None, None], "p_above": None}  # n/a without
        macros["GapConfirmShareJointLow"], macros["GapConfirmShareJointHigh"] = (  # the optimum's per-state returns
            format_number(None if v is None else 100 * v, 1) for v in share["ci95"])
        macros["GapConfirmShareJointP"] = format_p(share["p_above"])
    return macros
