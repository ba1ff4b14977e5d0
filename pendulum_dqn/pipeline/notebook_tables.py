"""The notebooks' Markdown tables from ``summary.json``'s parts, one function a table, so that a
notebook's cell says which table it shows and not how it is built."""

from __future__ import annotations

from ..analysis import numbers
from ..analysis.narration import readable
from ..analysis.tables import markdown
from .findings import MECHANISM_WORDS, detectable

RESPONSES = {"final": "final score (return)", "best": "checkpoint score (return)",
             "collapse": "collapse rate (below 0 is fewer)"}
"""The gap study's responses with their units: scores in discounted return, collapse as a rate difference."""


def config_table(config, fields) -> str:
    """``config``'s ``fields`` and their values, each with its docstring in agent/config.py (what it is
    and where its value comes from)."""
    from ..agent.config import field_docs

    notes = field_docs(type(config))

    def shown(value) -> str:
        if isinstance(value, float):
            return numbers.setting(value)
        return numbers.plain(value) if isinstance(value, int) and not isinstance(value, bool) else str(value)

    return markdown(["field", "value", "what it is"],
                    [[f"`{name}`", shown(getattr(config, name)), readable(notes.get(name, ""))] for name in fields])


def factors_table(design: dict) -> str:
    """The gap study's six factors, their fields and levels, then its two-factor alias chains."""
    rows = [[f"{f['letter']} = {f['name']}", f"`{f['field']}`", str(f["low"]), str(f["high"])]
            for f in design["factors"]]
    chains = "; ".join(" = ".join(chain) for chain in design["aliases"]["two_factor_chains"])
    return markdown(["factor", "field", "− (course)", "+"], rows) + f"\n\nTwo-factor alias chains: {chains}."


def interval_reading(effect: dict) -> str:
    """What a factor's interval alone says: helps, hurts or — (a collapse effect helps below 0)."""
    low, high = effect["ci95"] if effect["score"] != "collapse" else [-v for v in reversed(effect["ci95"])]
    return "helps" if low > 0 else "hurts" if high < 0 else "—"


def effects_table(effects: list[dict]) -> str:
    """The main effects on one response (``effects``: the gap summary's entries that share its ``score``):
    estimate and interval, the interval's reading, p, Holm's p, the verdict, and the design's power and MDE."""
    responses = {e["score"] for e in effects}
    if len(responses) != 1:
        raise ValueError(f"one table is one response's family; these effects have {sorted(responses)}")
    rows = [[e["label"], numbers.effect(e["estimate"], e["ci95"]), interval_reading(e), numbers.p_value(e["p"]),
             numbers.p_value(e["p_holm"]), f"**{e['verdict']}**", numbers.plain(e["design_power"]),
             numbers.plain(e["mde"])] for e in effects]
    return markdown(["factor", "effect [95% CI]", "unadjusted", "p", "p_Holm", "verdict", "design power", "MDE"], rows)


def interactions_table(interactions: list[dict]) -> str:
    """Each two-factor alias chain's contrast on the final score, with its interval."""
    return markdown(["alias chain", "effect [95% CI] (return)"],
                    [[" = ".join(i["names"]), numbers.effect(i["estimate"], i["ci95"])] for i in interactions])


def pilot_table(tests: list[dict], power: list[dict]) -> str:
    """Phase 2's planned tests beside phase 1's estimate of each measure (the pilot) and the rule."""
    by_id = {test["id"]: test for test in tests}
    return markdown(["claim", "measure", "phase 1's estimate (the pilot)", "the plan's rule"],
                    [[by_id[entry["id"]]["claim"], readable(by_id[entry["id"]]["measure"]),
                      numbers.plain(entry["pilot_estimate"]), readable(by_id[entry["id"]]["test"])]
                     for entry in power])


def verdict_table(tests: list[dict]) -> str:
    """Phase 2's verdicts: each test's estimate, interval, rule, unadjusted verdict, Holm's p and verdict (each
    claim's measure is in the pilot's table above it)."""
    return markdown(["phase 2 family", "claim", "estimate", "95% interval", "rule", "unadjusted", "p (Holm)",
                     "verdict"],
                    [[t["family"], t["claim"], numbers.plain(t["measured"]),
                      numbers.interval(t["ci95"]), readable(t["test"]), t["verdict_unadjusted"],
                      numbers.p_value(t["p_holm"]), f"**{t['verdict']}**"] for t in tests])


def readout_table(readout: dict) -> str:
    """The course's likely readout per arm and window: the median best smoothed training return, and
    how many runs reach 12.5 (which rounds to 13)."""
    return markdown(["arm", "window", "median best (return)", "runs reaching 12.5"],
                    [[arm, f"{window} episodes", numbers.plain(entry["median"]),
                      f"{entry['reaching']} of {entry['runs']}"]
                     for arm, windows in readout["arms"].items() for window, entry in windows.items()])


def claims_table(claims: list[dict]) -> str:
    """Phase 1's claims: measured value and interval, p, Holm's p, both verdicts, what was detectable."""
    return markdown(["phase 1 family", "claim", "measured [95% CI]", "p", "p_Holm", "unadjusted", "verdict",
                     "detectable"],
                    [[c["family"], c["name"], f"{numbers.plain(c['measured'])} {numbers.interval(c['ci95'])}",
                      numbers.p_value(c["p"]), numbers.p_value(c["p_holm"]), c["verdict_unadjusted"],
                      f"**{c['verdict']}**", detectable(c)] for c in claims])


ERRATIC_READINGS = (
    ("claims", "TargetErratic", "phase 1, the plan's family", "instability", "second",
     "removing the target, averaged over with and without replay"),
    ("claims_worded", "TargetErraticEarly", "phase 1, course-worded (added after the data)", "instability", "first",
     "removing the target, averaged over with and without replay"),
    ("phase2", "TargetErraticEarly", "phase 2, the plan (fresh seeds)", "fluctuation", "first", "no-target − standard"),
)
"""Where the course's "more erratic without the target" is decided: (summary key, test id, where, measure, the
half of training it covers, what is compared)."""


def erratic_table(summary: dict) -> str:
    """The course's one claim, "more erratic without the target", as each of its three tests measures it: the
    measure, the half of training, the comparison, the estimate with its interval, the verdict and the seeds.
    *Instability* is the mean |change| between successive evaluations, which counts a curve's rise; the
    *fluctuation* is the mean distance from the curve's running median, which does not."""
    sources = {"claims": summary.get("claims", []), "claims_worded": summary.get("claims_worded", []),
               "phase2": summary.get("phase2", {}).get("tests", [])}
    rows = []
    for key, test_id, where, measure, half, compared in ERRATIC_READINGS:
        test = next((entry for entry in sources[key] if entry["id"] == test_id), None)
        if test is None:  # a build without that test (a study of fewer variants)
            continue
        estimate = f"{numbers.plain(test['measured'])} {numbers.interval(test['ci95'])}"
        rows.append([where, measure, half, compared, estimate, f"**{test['verdict']}**", str(test["seeds"])])
    return markdown(["test", "measure", "half of training", "compared", "estimate [95% CI]", "verdict", "seeds"], rows)


def ablation_effects_table(effects: dict) -> str:
    """The 2 × 2 ablation's main effects and interaction, in final-score return, with intervals."""
    return markdown(["effect", "estimate [95% CI] (return)"],
                    [[name, numbers.effect(e["estimate"], e["ci95"])] for name, e in effects.items()])


def collapse_table(collapse: dict, groups: list[str]) -> str:
    """Per variant: its collapsed runs, the rate with its Wilson interval, and the dated collapses' episodes, with
    how many have no date."""
    rows = []
    for group in groups:
        c = collapse[group]
        dated = ", ".join(str(e) for e in c["episodes"] if e is not None) or "–"
        undated = sum(e is None for e in c["episodes"])  # the validation curve came back within Δ at the end
        dated += f" ({undated} without a date: the validation score came back)" if undated else ""
        rows.append([group, f"{c['count']}/{c['n']}",
                     f"{numbers.percent(c['rate'])}% {numbers.percent_interval(c['ci95'])}", dated])
    return markdown(["variant", "collapsed", "rate [95% Wilson CI]", "collapse episodes"], rows)


def collapse_changes_table(changes: dict) -> str:
    """Each diagnostic series' median change around the collapses, beside the same windows of the
    runs that kept their policy, with how many rose."""
    words = {"validation": "the validation return", **MECHANISM_WORDS}
    return markdown(["series", "collapsed runs: median change (rose)", "same windows, runs that kept: median (rose)"],
                    [[words.get(series, series), f"{numbers.signed(g['collapsed']['median'])} "
                      f"({g['collapsed']['rose']}/{g['collapsed']['n']})",
                      f"{numbers.signed(g['kept']['median'])} ({g['kept']['rose']}/{g['kept']['n']})"]
                     for series, g in changes.items()])


def robustness_table(robustness: list[dict], names: dict[str, str]) -> str:
    """Each claim's verdict at each margin δ and under each score."""
    first = robustness[0]
    header = ["claim", *(f"δ = {margin}" for margin in first["margins"]), *first["scores"]]
    return markdown(header, [[names[row["id"]], *row["margins"].values(), *row["scores"].values()]
                             for row in robustness])


def continuation_table(rows: list[dict]) -> str:
    """The extension's continued runs: before and after, and whether each came back within Δ."""
    return markdown(["variant", "seed", "collapsed at 1,000", "checkpoint before", "final before", "final after",
                     "within Δ of its checkpoint"],
                    [[r["variant"], str(r["seed"]), str(r["collapsed"]), numbers.plain(r["best_before"]),
                      numbers.plain(r["final_before"]), numbers.plain(r["final_after"]), str(r["recovered"])]
                     for r in rows])


def trial_table(tried, groups: dict[str, str]) -> str:
    """A try-it cell's runs: per seed, each group's final score; ``groups`` maps a group of ``tried``
    (a Study) to its column's heading."""
    seeds = tried.seeds(next(iter(groups)))
    scores = [tried.scores(group, "final") for group in groups]
    return markdown(["seed", *groups.values()],
                    [[str(seed), *(numbers.significant(values[index]) for values in scores)]
                     for index, seed in enumerate(seeds)])


def refinement_table(optimal) -> str:
    """Value iteration on each grid (a ``baselines.results`` optimum): E[V*(s0)], its change from
    the coarser grid, and the lookahead policy's discounted return on the test states."""
    changes = ["", *(numbers.significant(c) for c in optimal.refinement_changes())]
    return markdown(["grid", "E[V*(s0)]", "change", "lookahead return on the test states (discounted)"],
                    [[f"{n}×{n}", numbers.significant(value), change, numbers.significant(lookahead)]
                     for n, value, change, lookahead in zip(optimal.resolutions, optimal.expected_start_value,
                                                            changes, optimal.test_lookahead_discounted)])


def optimum_table(expected_value: float, controller: float) -> str:
    """The two numbers phase 1 calls the optimum: E[V*(s₀)] over the resets, and the optimal controller's
    100-step return on the test states, with what each is and which shares divide by it."""
    return markdown(["the optimum", "what it is", "value", "its shares"], [
        ["E[V*(s₀)]", "the infinite-horizon value, averaged over resets", numbers.significant(expected_value),
         "none: a check"],
        ["the optimal controller", "value iteration's policy, 100 steps from the test states",
         numbers.significant(controller), "phase 1's (04, 05, 07)"]])


def finite_horizon_table(horizon) -> str:
    """Each grid's mean of V*₁₀₀ over the test states (a ``baselines.finite_horizon`` FiniteHorizonOptimum),
    coarse to fine."""
    return markdown(["grid (θ × θ̇)", "mean of V*₁₀₀ over the test states"],
                    [[f"{n_theta}×{n_speed}", numbers.significant(mean)]
                     for (n_theta, n_speed), mean in zip(horizon.grids, horizon.means)])


WORD_GROUPS = ("training", "testing", "phase 2")
"""The groups of ``words_table``, each shown where a reader first needs it: 02 (training), 05 (testing) and
06 (phase 2's measures)."""


def words_table(group: str) -> str:
    """The words of one of WORD_GROUPS, each defined once, with the numbers that define them taken from the
    two plans (analysis/plan.py for phase 1, analysis/phase2_plan.py for phase 2)."""
    from ..analysis import phase2_plan, plan

    if group not in WORD_GROUPS:
        raise ValueError(f"unknown group of words {group!r}; choose from {', '.join(WORD_GROUPS)}")
    margin = (f"{numbers.setting(plan.MARGIN)} in discounted return, in both plans" if plan.MARGIN == phase2_plan.MARGIN
              else f"{numbers.setting(plan.MARGIN)} in phase 1 and {numbers.setting(phase2_plan.MARGIN)} in phase 2")
    rows = {
        "training": [
            ["*checkpoint*", "a run's weights at the evaluation where its greedy validation return was highest"],
            ["*final* weights", "a run's weights at the end of training"],
            ["*collapse*", f"the final weights score more than Δ = {numbers.setting(plan.COLLAPSE_MARGIN)} below "
             "the checkpoint on the test states: a good policy found and lost (phase 1's rule; phase 2 asks for "
             "a fall that lasts)"],
            ["the optimum", "the return of the best policy from the test states, what a score's share of the "
             "optimum divides by: notebook 03 computes the one 04, 05 and 07 use, and 06 a stricter one"]],
        "testing": [
            ["δ, the margin", f"how close counts as \"roughly\" or \"similar\": ± {margin}"],
            ["*holds*, *does not hold*, *inconclusive*", "a claim's verdict: its 95% interval lies on the claim's "
             "side of its rule, on the other side, or across it; a test whose Holm-adjusted p-value is above α "
             "is inconclusive too"],
            ["Holm's adjustment", "p-values raised for the number of tests in a family, so that the chance of any "
             f"false verdict in it stays at α = {numbers.setting(phase2_plan.ALPHA)}"],
            ["power, MDE", "the chance a test decides a true effect of a given size (the plans ask "
             f"{numbers.setting(phase2_plan.TARGET_POWER)}); the MDE is the smallest effect decided with that "
             "power"]],
        "phase 2": [
            ["*collapse* (phase 2)", f"the mean of the last {phase2_plan.COLLAPSE_LAST} evaluations lies more than "
             f"{numbers.setting(phase2_plan.COLLAPSE_MARGIN)} below the best mean of {phase2_plan.COLLAPSE_LAST} "
             "successive ones: a fall that lasts, not a dip at the last evaluation"],
            ["*instability* (phase 1)", "the mean absolute change of the validation score between successive "
             "evaluations; a rise from learning counts too"],
            ["*fluctuation* (phase 2)", "the mean distance of the validation curve from its running median over "
             f"{phase2_plan.FLUCTUATION_WINDOW} evaluations; a steady rise leaves it at 0"]],
    }[group]
    return markdown(["word", "what it means here"], rows)


def several_measures_table(summary: dict, lasting) -> str:
    """The words this study measures more than one way, each way a row: the four optima with what each divides,
    phase 1's and phase 2's collapse with standard's count under each (``lasting`` (S,), 1 where a standard run
    of phase 1 collapsed by phase 2's rule, ``phase2_plan.arm_collapsed``), and the three measures of "more
    erratic", whose verdicts ``erratic_table`` gives."""
    from ..analysis import phase2_plan, plan

    optimal, standard = summary["optimal"], summary["collapse"]["standard"]
    optimum = summary["optimum"]["optimum"]
    rows = [
        ["the optimum", "E[V*(s₀)], the infinite-horizon value averaged over resets (03)",
         numbers.significant(optimal["expected_start_value"]), "nothing: a check of the controller"],
        ["", "the optimal controller's 100-step return on phase 1's test states (03)",
         numbers.significant(optimal["test_discounted"]), "phase 1's shares (04, 05, 07's phase 1 rows)"],
        ["", "the best 100-step return on phase 1's test states (06)", numbers.significant(phase2_plan.PILOT_OPTIMUM),
         "05's stricter share; phase 2's pilot estimates"],
        ["", "the best 100-step return on phase 2's test states (06)", numbers.significant(optimum),
         "phase 2's shares, the verdicts that stand"],
        ["collapse", f"phase 1's: final more than Δ = {numbers.setting(plan.COLLAPSE_MARGIN)} below the checkpoint "
         "(counts a dip at the last evaluation)", f"standard: {standard['count']} of {standard['n']}",
         "phase 1's counts and tests (04, 07)"],
        ["", f"phase 2's: the last {phase2_plan.COLLAPSE_LAST} evaluations' mean more than "
         f"{numbers.setting(phase2_plan.COLLAPSE_MARGIN)} below the best {phase2_plan.COLLAPSE_LAST} successive",
         f"standard: {int(sum(lasting))} of {len(lasting)} (the same runs)", "phase 2's collapse tests (06)"],
        ["more erratic", "phase 1's instability, second half; phase 1's instability, first half (the course's "
         "wording); phase 2's fluctuation, first half", "under “The course report's claims”",
         "one claim, three tests, its verdicts side by side there"],
    ]
    return markdown(["word", "measured as", "value", "what it decides"], rows)
