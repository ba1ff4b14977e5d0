"""Two-level factorial designs: the regular fraction, its aliases, and effects with intervals.

A design with K factors, each at −1 or +1, is a set of cells (rows of ±1). A regular
fraction 2^(K−p) (Box, Hunter & Hunter, *Statistics for Experimenters*, ch. 6) takes the
full factorial of the first K − p factors and sets each of the other p to a product of
them, its *generator* (``{"E": "ABC"}``: E = A·B·C). Factors are named by letters A, B, ...
in column order. The generators define the *defining relation*, the words equal to the
identity (I = ABCE = ...); an effect is aliased with its product with each word. The
*resolution* is the shortest word's length: at IV, no main effect is aliased with another
main effect or a two-factor interaction, and two-factor interactions are aliased in chains.

An effect is the mean response at "+" minus the mean at "−" of its column (for an
interaction, the product of its factors' columns): twice the coefficient of the ±1-coded
linear model, which in an orthogonal design every effect is estimated from all runs.

Intervals come from a residual bootstrap within cells: each resample keeps every cell's
mean and draws its runs' residuals from that cell's own, inflated by √(n/(n − 1)) so
that their spread is unbiased (Davison & Hinkley 1997, §6.2). It assumes no normality
(one collapsed run is a heavy tail, and stays in its cell), and each resample keeps the
design's balance, so an effect's resampled estimates stay free of the other effects.
"""

from __future__ import annotations

import dataclasses
import itertools
import string

import numpy as np

EFFECT_RESAMPLES = 10_000
"""Enough for a one-sided p-value of 1e-4: Holm's strictest level in a family of 6 is 0.0042."""
EFFECT_SEED = 1978
"""Fixed so that every interval and p-value is the same on every rebuild (Box, Hunter & Hunter, 1st ed.)."""


def letters(n_factors: int) -> str:
    """The factor names of a design with ``n_factors`` columns: 'ABCDEF' for 6."""
    if not 1 <= n_factors <= 26:
        raise ValueError(f"a design names its factors A to Z: 1 to 26 factors, got {n_factors}")
    return string.ascii_uppercase[:n_factors]


def _word(text: str) -> frozenset[str]:
    return frozenset(text)


def _text(word: frozenset[str]) -> str:
    return "".join(sorted(word)) or "I"


@dataclasses.dataclass(frozen=True)
class Design:
    """A regular two-level fraction: the cells (C, K) of ±1 and the generators that made them."""

    n_factors: int
    generators: dict[str, str]
    """Generated factor → the word of base factors it equals, e.g. {'E': 'ABC', 'F': 'BCD'}."""
    cells: np.ndarray
    """(C, K) int8 of ±1, the base factors in standard (Yates) order: A alternates fastest."""

    @classmethod
    def regular(cls, n_factors: int, generators: dict[str, str] | None = None) -> Design:
        """The 2^(K − p) fraction with the given generators (none: the full factorial)."""
        generators = dict(generators or {})
        names = letters(n_factors)
        base = names[: n_factors - len(generators)]
        if set(generators) != set(names[len(base):]):
            raise ValueError(f"the generated factors must be the last {len(generators)} of {names}, "
                             f"got {sorted(generators)}")
        for factor, word in generators.items():
            if len(word) < 2 or set(word) - set(base) or len(set(word)) != len(word):
                raise ValueError(f"generator {factor} = {word}: a product of two or more distinct base "
                                 f"factors of {base}")
        rows = np.array([levels[::-1] for levels in itertools.product((-1, 1), repeat=len(base))], dtype=np.int8)
        columns = {name: rows[:, i] for i, name in enumerate(base)}
        for factor in names[len(base):]:
            columns[factor] = np.prod([columns[f] for f in generators[factor]], axis=0).astype(np.int8)
        cells = np.stack([columns[name] for name in names], axis=1)
        design = cls(n_factors, generators, cells)
        if len({tuple(row) for row in cells}) != len(cells):
            raise ValueError(f"generators {generators} repeat cells")
        return design

    @property
    def names(self) -> str:
        return letters(self.n_factors)

    def defining_relation(self) -> list[str]:
        """Every word equal to the identity, shortest first: the generators' words and their products."""
        words = [_word(word + factor) for factor, word in self.generators.items()]
        relation = set()
        for count in range(1, len(words) + 1):
            for subset in itertools.combinations(words, count):
                product = frozenset()
                for word in subset:
                    product = product ^ word
                relation.add(product)
        return sorted((_text(word) for word in relation), key=lambda text: (len(text), text))

    def resolution(self) -> int | None:
        """The shortest word of the defining relation; None for a full factorial (nothing is aliased)."""
        relation = self.defining_relation()
        return min(len(word) for word in relation) if relation else None

    def aliases(self, effect: str) -> list[str]:
        """The effects aliased with ``effect`` ('A', 'AB', ...), shortest first."""
        word = _word(effect)
        if not word or word - set(self.names):
            raise ValueError(f"an effect is a word of the factors {self.names}, got {effect!r}")
        return sorted((_text(word ^ _word(other)) for other in self.defining_relation()),
                      key=lambda text: (len(text), text))

    def two_factor_chains(self) -> list[list[str]]:
        """The two-factor interactions grouped by alias chain: each chain is estimated as one
        contrast; a chain of one is estimated clear of other two-factor interactions."""
        chains, seen = [], set()
        for pair in itertools.combinations(self.names, 2):
            effect = "".join(pair)
            if effect in seen:
                continue
            chain = [effect] + [alias for alias in self.aliases(effect) if len(alias) == 2]
            seen.update(chain)
            chains.append(chain)
        return chains

    def column(self, effect: str) -> np.ndarray:
        """The ±1 contrast column (C,) of ``effect``: the product of its factors' columns."""
        indices = [self.names.index(letter) for letter in effect]
        return np.prod(self.cells[:, indices], axis=1).astype(np.int8)


def effect_estimates(columns: np.ndarray, responses: np.ndarray) -> np.ndarray:
    """Mean response at +1 minus mean at −1 of each contrast column.

    Args:
        columns: (N, M) ±1 per run and contrast, balanced (as many +1 as −1 in each column).
        responses: (..., N) one response per run, any leading axes (e.g. bootstrap resamples).

    Returns:
        (..., M) the effects.
    """
    columns = np.asarray(columns, dtype=np.float64)
    return np.asarray(responses, dtype=np.float64) @ columns / (len(columns) / 2)


def within_cell_residuals(responses: np.ndarray, cell_of_run: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each run's cell mean and its residual from it, inflated by √(n/(n − 1)) so that the
    residuals' spread is unbiased (0 for a cell of one run); (N,) each."""
    responses = np.asarray(responses, dtype=np.float64)
    cell_of_run = np.asarray(cell_of_run)
    counts = np.bincount(cell_of_run)
    means = (np.bincount(cell_of_run, weights=responses) / np.maximum(counts, 1))[cell_of_run]
    n = counts[cell_of_run]
    inflation = np.sqrt(n / np.maximum(n - 1, 1)) * (n > 1)
    return means, (responses - means) * inflation


def within_cell_resamples(responses: np.ndarray, cell_of_run: np.ndarray, *, resamples: int = EFFECT_RESAMPLES,
                          seed: int = EFFECT_SEED) -> np.ndarray:
    """Residual-bootstrap resamples of the responses (N,), each run's cell in ``cell_of_run`` (N,);
    (resamples, N). Each cell keeps its mean and draws its residuals, inflated by √(n/(n − 1)),
    from its own runs; a cell of one run keeps its value."""
    cell_of_run = np.asarray(cell_of_run)
    means, residuals = within_cell_residuals(responses, cell_of_run)
    rng = np.random.default_rng(seed)
    draws = np.empty((resamples, len(means)))
    for cell in np.unique(cell_of_run):
        runs = np.flatnonzero(cell_of_run == cell)
        draws[:, runs] = means[runs] + residuals[runs][rng.integers(0, len(runs), (resamples, len(runs)))]
    return draws


def one_sided_p_values(estimate_draws: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bootstrap p-values of 'the effect is > 0' and of 'the effect is < 0' from resampled
    estimates (B, M): (1 + #draws on the other side of 0) / (B + 1), each (M,). Each is below
    0.025 exactly when the 95% percentile interval excludes 0 on its side."""
    draws = np.asarray(estimate_draws, dtype=np.float64)
    total = len(draws) + 1
    return (1 + (draws <= 0).sum(0)) / total, (1 + (draws >= 0).sum(0)) / total


def percentile_intervals(estimate_draws: np.ndarray, confidence: float = 0.95) -> np.ndarray:
    """(M, 2) percentile intervals of resampled estimates (B, M)."""
    low, high = np.quantile(estimate_draws, [(1 - confidence) / 2, (1 + confidence) / 2], axis=0)
    return np.stack([low, high], axis=1)
