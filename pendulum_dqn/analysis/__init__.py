"""What the results say. May import ``env``, ``agent``, ``training`` and ``storage``.

- ``evaluation``: rollouts, the state grid of the maps, visitation
- ``statistics``: means, spreads, t and bootstrap intervals, IQM, probability of improvement, profiles
- ``plan``: the analysis plan: families, margins, scores, designs, seeds, α and the deviations from it
- ``verdicts``: the decision rules with three outcomes and their p-values
- ``multiplicity``: Holm's step-down adjustment
- ``power``: design power by simulation, before a design is run
- ``claims``: the course report's claims as pre-declared tests, and as the course words them
- ``robust``: the declared robustness checks: IQM with a bootstrap, pooled-t effects, |R| − |T|
- ``ablation``: the four variants as a 2 × 2 factorial
- ``collapse``: runs that found a good policy and lost it
- ``diagnostics``: what each run estimated at each evaluation, around its collapse (exploratory)
- ``factorial``: two-level designs, their aliases, effects with a within-cell bootstrap
- ``gap_study``: the gap study's factorial and its confirmation
- ``extension``: continued runs and long runs (exploratory): do collapsed runs come back
- ``phase2_plan``: phase 2's confirmatory plan, fixed before its data, its digests beside it
- ``phase2_measures``: fluctuation about a running median, and collapse that persists
- ``phase2_analysis``: phase 2's tests decided on its runs, Holm within each family
- ``phase2_design``: phase 2's design power from phase 1's runs, and what it costs
- ``replication``: how often a verdict replicates between two draws of the same study, per protocol
- ``sensitivity``: a sweep's cells and their scores
- ``views``: the policy views a figure shows, a network's, a table's or the optimum's
- ``numbers``: the one formatter: every number a reader sees, in prose or in pdflatex
- ``narration``: the sentences the notebooks print after their figures
- ``predictions``: each variant's stated expectation, read against its runs by paired intervals
- ``exercises``: the answers to the notebooks' exercises, computed from the runs they show
- ``figures``: one function per figure
- ``tables``: the ablation table's values and its Markdown form
"""
