"""The report's confirmatory part in LaTeX, from ``summary.json``'s ``phase2``, ``replication`` and
``optimum``: the macros its text quotes and the one table of confirmatory verdicts, each beside
the same test's verdict in phase 1 and in the earlier training of phase 1 (``PREVIOUS_RELEASE``)."""

from __future__ import annotations

import statistics

from ..analysis import numbers
from ..analysis.figures import REPLICATION_TITLES
from ..analysis.phase2_plan import COURSE_READOUT_WINDOWS, POWERED
from ..analysis.plan import PREVIOUS_RELEASE
from .latex import latex_escape, macro_name
from .latex_tables import booktabs
from .machines import PHASE2_TRAININGS

PROTOCOL = "t/final/holm"
"""The plan's own protocol among the replication study's: the mean's t-interval, the final score, Holm."""

EARLIER = {"StandardThirteen": "claim:StandardThirteen", "NoReplayEleven": "claim:NoReplayEleven",
           "NoTargetTen": "claim:NoTargetTen", "NoTargetSimilar": "claim:NoTargetSimilar",
           "ConfirmedReachesTarget": "confirmation"}
"""The phase-2 tests that phase 1's own plan tested by the same rule, by its key in PREVIOUS_RELEASE."""

SHORT = {"holds": "holds", "does not hold": "does not hold", "inconclusive": "inconc."}


def phase1_verdicts(data: dict) -> dict[str, str]:
    """Per phase-2 test, the verdict on phase 1's runs: a course claim by the phase-2 rule and family
    on phase 1's seeds (the replication study's ``phases``), the share test on phase 1's confirmation
    runs by phase 2's rule against the same optimum of phase 1's test states (unadjusted)."""
    verdicts = dict(((data.get("replication") or {}).get("phases") or {}).get("phase 1", {}).get(PROTOCOL, {}))
    share_test = (data.get("phase2") or {}).get("phase1_share_test")
    if share_test:
        verdicts["ConfirmedReachesTarget"] = share_test["verdict"]
    return verdicts


def earlier_verdicts() -> dict[str, str]:
    """Per phase-2 test with a same-rule test in phase 1's plan, the earlier training's verdict."""
    return {test: PREVIOUS_RELEASE.verdicts[key] for test, key in EARLIER.items()}


def pilot_chances_text(entry: dict) -> str:
    """The chance of "holds" / "does not hold" at phase 1's own estimate, by the same simulation."""
    chances = entry["at_pilot_estimate"]
    return f"{numbers.tex(chances['holds'])}/{numbers.tex(chances['does not hold'])}"


def design_power_text(entry: dict) -> str:
    """A test's design power: the least over its named points, marked with a dagger when the plan did
    not size its seeds for it."""
    least = min(point["power"] for point in entry["powers"])
    return numbers.tex(least) + ("" if entry["id"] in POWERED else r"$^\dagger$")


def confirmatory_table_latex(data: dict) -> str:
    """Every planned test in one table: its claim, seeds, estimate with the 95% interval, the rule,
    Holm's p within its family, the verdict, its design power, and the same test's verdicts in phase 1
    and in phase 1's earlier training."""
    phase2 = data["phase2"]
    power = {entry["id"]: entry for entry in phase2["power"]}
    before, earlier = phase1_verdicts(data), earlier_verdicts()
    rows, family = [], None
    for test in phase2["tests"]:
        if test["family"] != family:
            family = test["family"]
            rows.append(rf"\multicolumn{{10}}{{@{{}}l}}{{\emph{{family {family}}}}}")
        low, high = (numbers.tex(v) for v in test["ci95"])
        rows.append(rf"\raggedright {latex_escape(test['claim'])} & {test['seeds']} & "
                    rf"${numbers.tex(test['measured'])}$ $[{low}, {high}]$ & "
                    rf"\raggedright {latex_escape(test['test'].replace('95% CI ', ''))} & "
                    rf"{numbers.p_value(test['p_holm'])} & "
                    rf"\textbf{{{SHORT[test['verdict']]}}} & {design_power_text(power[test['id']])} & "
                    rf"{pilot_chances_text(power[test['id']])} & "
                    rf"{SHORT.get(before.get(test['id']), '--')} & {SHORT.get(earlier.get(test['id']), '--')}")
    return booktabs(r"@{}p{0.24\textwidth}rlp{0.15\textwidth}rlllll@{}",
                    [r"claim & $n$ & estimate [95\% CI] & decided by the CI & $p_\mathrm{Holm}$ & "
                     r"\textbf{verdict} & power & P(h/n) & phase 1 & earlier"], rows)


def names(tests: list[dict], verdict: str) -> str:
    """The claims with ``verdict``, each with its estimate and interval, for the text."""
    chosen = [rf"``{latex_escape(t['claim'])}'' (${numbers.tex(t['measured'])}$ "
              rf"$[{numbers.tex(t['ci95'][0])}, {numbers.tex(t['ci95'][1])}]$)"
              for t in tests if t["verdict"] == verdict]
    return "; ".join(chosen) if chosen else "none"


def phase2_macros(data: dict) -> dict[str, str]:
    """Every number of phase 2, the optimum and the replication study that the report quotes."""
    phase2 = data.get("phase2")
    if not phase2:
        return {}
    macros = {**provenance_macros(phase2), **pilot_macros(data), **verdict_macros(phase2),
              **optimum_macros(data.get("optimum"), phase2["tests"]), **readout_macros(phase2["course_readout"]),
              **replication_macros(data.get("replication")), **protocol_macros(data), **power_macros(phase2)}
    gap = phase2["gap_closed"]
    macros["PhaseTwoGapClosed"] = numbers.tex(100 * gap["estimate"], 0)
    macros["PhaseTwoGapClosedLow"], macros["PhaseTwoGapClosedHigh"] = (numbers.tex(100 * v, 0) for v in gap["ci95"])
    if data.get("optimum"):
        macros["PhaseTwoMarginShare"] = numbers.tex(100 * phase2["margin"] / data["optimum"]["optimum"], 0)
    finals = phase2.get("per_seed", {}).get("scores", {})
    if "no-replay" in finals:  # the heavy tail the mean's interval carries
        macros["PhaseTwoNoReplayLowest"] = numbers.tex(min(finals["no-replay"]["final"]))
    before = phase1_verdicts(data)
    macros["PhaseOneMovedCount"] = numbers.tex(sum(t["verdict"] != before.get(t["id"], t["verdict"])
                                                     for t in phase2["tests"]))
    macros["PhaseOneCompared"] = numbers.tex(sum(t["id"] in before for t in phase2["tests"]))
    return macros


def provenance_macros(phase2: dict) -> dict[str, str]:
    """The plan's commit, digest and its runs, the seeds and test states, the hardware and time, the
    plan's level, margins and deviations."""
    provenance = phase2["provenance"]
    wall = phase2.get("training_wall_time_s")
    macros = {"PhaseTwoPlanCommit": ", ".join(c[:7] for c in provenance["plan_commits"]) or "none recorded",
              "PhaseTwoTrainingCommit": ", ".join(c[:7] for c in provenance["trained_at_commits"]) or "none recorded",
              "PhaseTwoFirstTrainingCommit": PHASE2_TRAININGS[0][0],
              "PhaseTwoTrainingsSentence": latex_escape("; ".join(f"{commit}, {what}"
                                                                   for commit, what in PHASE2_TRAININGS)),
              "PhaseTwoDigest": phase2["plan_digest_recorded"][:12],
              "PhaseTwoDigestRuns": numbers.tex(provenance["plan_digests"].get(phase2["plan_digest_recorded"], 0)),
              "PhaseTwoRuns": numbers.tex(sum(phase2["seeds"].values())),
              "PhaseTwoFirstSeed": numbers.tex(phase2["first_seed"]),
              "PhaseTwoLastSeed": numbers.tex(phase2["first_seed"] + max(phase2["seeds"].values()) - 1),
              "PhaseTwoTestSeed": str(phase2["test_seed"]),
              "PhaseTwoHardware": latex_escape("; ".join(phase2.get("hardware") or ["unrecorded"])),
              "PhaseTwoWallTimeMinutes": numbers.tex(wall / 60 if wall is not None else None, 1),
              "PhaseTwoMargin": numbers.setting(phase2["margin"], latex=True),
              "PhaseTwoAlpha": numbers.setting(phase2["alpha"], latex=True),
              "PhaseTwoCollapseNoise": numbers.setting(phase2["collapse_noise"], latex=True),
              "PhaseTwoDeviationCount": numbers.tex(len(phase2["deviations"]))}
    for arm, seeds in phase2["seeds"].items():
        macros[macro_name("phase two seeds", arm)] = numbers.tex(seeds)
    return macros


def pilot_macros(data: dict) -> dict[str, str]:
    """What the plan's text cites of phase 1: a score's standard error over the test states, the
    collapses dated at its last two evaluations, and its confirmation under phase 2's share test."""
    macros = {"PilotOptimum": numbers.tex(data["phase2"].get("pilot_optimum"))}
    errors = [data["agents"][variant]["final_discounted"]["evaluation_se"] for variant in data.get("variants", [])
              if variant in data.get("agents", {})]
    if errors:
        macros["PhaseOneStatesSeLow"], macros["PhaseOneStatesSeHigh"] = numbers.tex(min(errors)), numbers.tex(
            max(errors))
    dated = [run["collapse_episode"] for entry in data.get("collapse_diagnostics", {}).values()
             for run in entry["runs"] if run["collapsed"] and run["collapse_episode"] is not None]
    last = (data.get("study") or {}).get("config", {}).get("episodes")
    if dated and last:
        macros["PhaseOneDatedCollapses"] = numbers.tex(len(dated))
        macros["PhaseOneLateCollapses"] = numbers.tex(sum(episode >= last - 10 for episode in dated))
    share_test = data["phase2"].get("phase1_share_test")
    if share_test:
        macros["PhaseOneShareTestVerdict"] = share_test["verdict"]
        macros["PhaseOneShareTest"] = numbers.tex(share_test["measured"])
        macros["PhaseOneShareTestLow"], macros["PhaseOneShareTestHigh"] = (numbers.tex(v) for v in share_test["ci95"])
    return macros


def verdict_macros(phase2: dict) -> dict[str, str]:
    """Each planned test's estimate, interval, verdict, Holm's p and spread; the counts of each verdict,
    the decided claims in words, and Holm's changes."""
    tests, macros = phase2["tests"], {}
    for test in tests:
        name = macro_name("phase two", test["id"])
        macros[name] = numbers.tex(test["measured"])
        macros[name + "Low"], macros[name + "High"] = (numbers.tex(v) for v in test["ci95"])
        macros[name + "Verdict"] = test["verdict"]
        macros[name + "PHolm"] = numbers.p_value(test["p_holm"])
        macros[name + "Sd"] = numbers.tex(test["sd"])
    counts = {v: sum(t["verdict"] == v for t in tests) for v in ("holds", "does not hold", "inconclusive")}
    macros.update(PhaseTwoTests=numbers.tex(len(tests)), PhaseTwoHoldCount=numbers.tex(counts["holds"]),
                  PhaseTwoNotCount=numbers.tex(counts["does not hold"]),
                  PhaseTwoOpenCount=numbers.tex(counts["inconclusive"]),
                  PhaseTwoHoldList=names(tests, "holds"), PhaseTwoNotList=names(tests, "does not hold"),
                  PhaseTwoOpenNames="; ".join(f"``{latex_escape(t['claim'])}''" for t in tests
                                              if t["verdict"] == "inconclusive") or "none")
    changed = [t for t in tests if t["verdict"] != t["verdict_unadjusted"]]
    macros["PhaseTwoHolmSentence"] = ("Holm's adjustment leaves inconclusive what the raw interval decided for "
                                      + "; ".join(rf"``{latex_escape(t['claim'])}'' (raw: {t['verdict_unadjusted']}, "
                                                  rf"$p_\mathrm{{Holm}} = {numbers.p_value(t['p_holm'])}$)"
                                                  for t in changed)
                                      + "." if changed else "Holm's adjustment changes no verdict.")
    return macros


def power_macros(phase2: dict) -> dict[str, str]:
    """The tests the budget could not power, and each test's pilot spread, estimate and chance of
    "holds" at that estimate."""
    claims = {test["id"]: test["claim"] for test in phase2["tests"]}
    unpowered = [entry for entry in phase2["power"] if not entry["powered"]]
    macros = {"PhaseTwoUnpoweredCount": numbers.tex(len(unpowered)),
              "PhaseTwoUnpowered": "; ".join(f"``{latex_escape(claims[e['id']])}'' ({e['seeds']} seeds of the "
                                             f"{e['seeds_for_target']} it needs)" for e in unpowered) or "none"}
    for entry in phase2["power"]:
        name = macro_name("phase two", entry["id"])
        macros[name + "PilotSd"] = numbers.tex(entry["pilot_sd"])
        macros[name + "PilotEstimate"] = numbers.tex(entry["pilot_estimate"])
        macros[name + "AtPilotHolds"] = numbers.tex(entry["at_pilot_estimate"]["holds"])
    return macros


def optimum_macros(optimum: dict | None, tests: list[dict]) -> dict[str, str]:
    """The one optimum: its value, error bound, order, grids, the feasible policy's return, and the
    confirmed cell's share of it."""
    if not optimum:
        return {}
    grids = [f"{a}\\texttimes{{}}{b}" for a, b in optimum["grids"]]
    means = [numbers.tex(m, 3) for m in optimum["means"]]
    macros = {"OptimumValue": numbers.tex(optimum["optimum"], 2),
              "OptimumBound": numbers.tex(optimum["error_bound"], 3),
              "OptimumOrder": numbers.tex(optimum["order"], 2),
              "OptimumFeasible": numbers.tex(optimum["feasible_return"], 2),
              "OptimumGrids": ", ".join(grids[:-1]) + " and " + grids[-1],
              "OptimumGridMeans": ", ".join(means[:-1]) + " and " + means[-1],
              "OptimumStates": numbers.tex(optimum["states"]),
              "OptimumStatesSe": numbers.tex(statistics.stdev(optimum["per_state"])
                                               / len(optimum["per_state"]) ** 0.5),
              "OptimumPlanned": numbers.tex(optimum["plan_optimum"], 4),
              "OptimumComputed": numbers.tex(optimum["optimum"], 4)}
    for test in tests:
        if test["id"] == "ConfirmedReachesTarget":
            macros["PhaseTwoConfirmedShare"] = numbers.tex(100 * test["measured"] / optimum["optimum"], 1)
            low, high = (numbers.tex(100 * v / optimum["optimum"], 1) for v in test["ci95"])
            macros["PhaseTwoConfirmedShareLow"], macros["PhaseTwoConfirmedShareHigh"] = low, high
        if test["id"] == "StandardThirteen":
            macros["PhaseTwoStandardShare"] = numbers.tex(100 * test["measured"] / optimum["optimum"], 0)
    return macros


def readout_macros(readout: dict) -> dict[str, str]:
    """Per arm and window, the median best smoothed training return and how many runs reach the threshold."""
    macros = {"ReadoutThreshold": numbers.setting(readout["threshold"], latex=True)}
    for arm, windows in readout["arms"].items():
        for window in map(str, COURSE_READOUT_WINDOWS):  # a run shorter than a window has none: n/a
            entry = windows.get(window, {})
            name = macro_name("readout", arm, window)
            macros[name] = numbers.tex(entry.get("median"))
            macros[name + "Reaching"] = numbers.tex(entry.get("reaching"))
            macros[name + "Runs"] = numbers.tex(entry.get("runs"))
    return macros


def plan_rows(replication: dict, size: int) -> list[dict]:
    """The replication study's rows at ``size`` seeds a draw under the plan's protocol, one per claim."""
    return [row for row in replication["rows"] if row["size"] == size and row["protocol"] == PROTOCOL]


def mid_size(sizes: list[int]) -> int:
    """The replication size the text quotes beside the largest: the one nearest 10 seeds a study."""
    return min(sizes, key=lambda size: (abs(size - 10), size))


def replication_macros(replication: dict | None) -> dict[str, str]:
    """Under the plan's protocol, per size: the median and the range over the course claims of how
    often two disjoint draws agree, how often both decided, and how often one draw agrees with the
    pool; and over every protocol and size, the largest share of draws that decided against the
    pool's verdict, and of pairs that decided opposite ways."""
    if not replication or not replication.get("rows"):
        return {}
    macros = {"ReplicationPoolSeeds": numbers.tex(replication["pool_seeds"]),
              "ReplicationDraws": numbers.tex(replication["draws"]),
              "ReplicationSizes": ", ".join(map(str, replication["sizes"][:-1])) + f" and {replication['sizes'][-1]}"}
    sizes = {"mid": mid_size(replication["sizes"]), "max": max(replication["sizes"])}
    macros["ReplicationMidSize"], macros["ReplicationMaxSize"] = (numbers.tex(size) for size in sizes.values())
    macros["ReplicationMaxUsed"] = numbers.tex(2 * sizes["max"])
    for label, size in sizes.items():
        rows = plan_rows(replication, size)
        for key, what in (("pairs_agree", "agree"), ("pairs_both_decided", "both decided"),
                          ("single_agrees_with_pool", "single agrees")):
            shares = [row[key]["share"] for row in rows]
            name = macro_name("replication", what, label)
            macros[name] = numbers.tex(100 * statistics.median(shares), 0)
            macros[name + "Low"], macros[name + "High"] = (numbers.tex(100 * min(shares), 1),
                                                           numbers.tex(100 * max(shares), 1))
    opposite = max(replication["rows"], key=lambda row: row["single_opposite_to_pool"]["share"])
    macros["ReplicationOppositeMax"] = numbers.tex(100 * opposite["single_opposite_to_pool"]["share"], 1)
    macros["ReplicationPairsOppositeMax"] = numbers.tex(
        100 * max(row["pairs_opposite"]["share"] for row in replication["rows"]), 1)
    return macros


PROTOCOL_WORDS = {"t": "mean", "iqm": "IQM", "final": "final", "checkpoint": "checkp.", "holm": "Holm", "none": "none"}
MARKS = {"holds": "H", "does not hold": "N", "inconclusive": r"$\cdot$"}


def protocol_table_latex(data: dict) -> str:
    """Phase 2's course claims decided under each of the replication study's eight protocols, on the seeds
    all four variants share (H holds, N does not hold, · inconclusive); the plan's protocol first."""
    phases = data["replication"]["phases"]["phase 2"]
    protocols = [PROTOCOL, *(p for p in data["replication"]["protocols"] if p != PROTOCOL)]
    header = [" & " + " & ".join(rf"\rotatebox{{90}}{{{' '.join(PROTOCOL_WORDS[w] for w in p.split('/'))}}}"
                                 for p in protocols)]
    claims = [test["id"] for test in data["phase2"]["tests"] if test["family"] == "course"]
    rows = [latex_escape(REPLICATION_TITLES.get(claim, claim)) + " & "
            + " & ".join(MARKS[phases[p][claim]] if claim in phases[p] else "--" for p in protocols)
            for claim in claims]
    return booktabs("@{}l" + "c" * len(protocols) + "@{}", header, rows)


def quotes_table_latex(data: dict) -> str:
    """Each course claim of phase 2 beside the course report's own words and what phase 2 measures."""
    rows = [rf"\raggedright {latex_escape(t['claim'])} & \raggedright\emph{{``{latex_escape(t['course_quote'])}''}} & "
            rf"\raggedright\arraybackslash {latex_escape(t['measure'])}"
            for t in data["phase2"]["tests"] if t["family"] == "course"]
    return booktabs(r"@{}p{0.2\textwidth}p{0.42\textwidth}p{0.32\textwidth}@{}",
                    [r"claim & the course report's words & what phase 2 measures, per seed"], rows)


def protocol_macros(data: dict) -> dict[str, str]:
    """How phase 2's course verdicts move with the protocol: the claims whose verdict under the IQM, or
    on the checkpoint score, differs from the plan's protocol's."""
    phases = ((data.get("replication") or {}).get("phases") or {}).get("phase 2")
    if not phases:
        return {}
    plan_verdicts = phases[PROTOCOL]
    macros = {}
    for name, protocol in (("Iqm", "iqm/final/holm"), ("Checkpoint", "t/checkpoint/holm")):
        moved = [f"``{latex_escape(REPLICATION_TITLES.get(c, c))}'' ({plan_verdicts[c]} \\textrightarrow{{}} {v})"
                 for c, v in phases[protocol].items() if c in plan_verdicts and v != plan_verdicts[c]]
        macros[f"PhaseTwoMovedBy{name}"] = "; ".join(moved) or "none"
        macros[f"PhaseTwoMovedBy{name}Count"] = numbers.tex(len(moved))
        macros[f"PhaseTwoDecidedBy{name}"] = numbers.tex(sum(v != "inconclusive" for v in phases[protocol].values()))
    macros["PhaseTwoDecidedByPlan"] = numbers.tex(sum(v != "inconclusive" for v in plan_verdicts.values()))
    macros["PhaseTwoProtocolClaims"] = numbers.tex(len(plan_verdicts))
    return macros
