"""Every figure of the study, one function each, written byte-for-byte reproducibly.

Each function returns a matplotlib ``Figure`` (no pyplot, so no global state and no
display needed) and, given ``out`` (a path without suffix), writes ``out.pdf`` for the
report and ``out.png`` for notebooks and README. Metadata that would change between
runs (dates, versions) is left out, so two runs write identical bytes.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Wedge

from ..env.dynamics import PendulumConfig
from ..storage.atomic import write_atomically
from ..storage.study import Study
from . import numbers
from .evaluation import Rollouts, StateGrid

FORMATS = ("pdf", "png")
PNG_DPI = 150
SCREEN_DPI = 170
"""The notebooks' inline figures: the paper's column-sized figure (3.5 in, text TEXT_PT) drawn 595 px
wide, so that its smallest text is 7.05 × 170 / 96 = 12.5 pt on a 96-dpi screen, where JupyterLab
shows an image pixel for pixel (a full-page figure, 1,190 px, it narrows to the notebook's width). At
140 dpi, 490 px, readers of the notebooks found the figures small. The paper's files keep their size
(save_figure)."""
SCREEN_POINTS_PER_INCH = 96
"""A screen's CSS pixels per inch, at which a browser draws 1 pt as 96/72 px."""
VARIANT_COLOURS = {"standard": "#1b6ca8", "no-target": "#e07b00", "no-replay": "#2a9d4b",
                   "no-replay-no-target": "#c0392b", "q-learning": "#7d3c98", "optimal": "#222222",
                   "confirmed cell": "#b8860b"}
DECIDED_COLOURS = {"helps": "#2a9d4b", "hurts": "#c0392b", "inconclusive": "#777777"}
"""The gap study's effect verdicts (analysis.gap_study)."""
UPRIGHT_NOTE = "θ = 0 is upright"
CELLS_XLABEL = "final share of the optimum"
"""The gap study's per-cell figure's axis (its caption says: on the test states)."""
TEXT_PT = 7.05
"""Titles and axis labels. Each figure is drawn at about the width the report prints it (one column,
3.5 in, or the full page, 7 in), so sizes in points are about the printed sizes (see SMALL_PT)."""
SMALL_PT = 7.05
"""Tick labels, legends and annotations: the smallest text. The report asks for at least 7 pt as
printed (tests/report_layout.py reads every figure's fonts and the width LaTeX prints it at), and a
figure drawn 3.5 in wide prints at \\columnwidth, 252 TeX points or 3.487 in: 7.05 pt prints at 7.02."""


def print_style(*axes) -> None:
    """Tick labels at :data:`SMALL_PT` and axis labels at :data:`TEXT_PT` on every axis given."""
    for axis in axes:
        axis.tick_params(labelsize=SMALL_PT)
        axis.xaxis.label.set_size(TEXT_PT)
        axis.yaxis.label.set_size(TEXT_PT)


def unwrapped_angle(angles: np.ndarray) -> np.ndarray:
    """Angles (T,) wrapped to [-π, π), made continuous: each crossing of hanging down (±π) adds or takes
    off 2π instead of jumping, so a swing through the bottom stays one stroke and a full turn climbs by 2π.
    Upright is then any even multiple of π, hanging down any odd one. (T,)."""
    return np.unwrap(np.asarray(angles, dtype=np.float64))


def angle_ticks(low: float, high: float, most: int = 7) -> tuple[list[float], list[str]]:
    """Ticks at multiples of π between ``low`` and ``high`` (rad), each named upright or down (every second
    multiple, a few more when the range spans many turns, so that at most ``most`` are drawn)."""
    first, last = math.floor(low / math.pi), math.ceil(high / math.pi)
    step = max(1, math.ceil((last - first + 1) / most))
    ticks = [k for k in range(first, last + 1) if k % step == 0]
    names = [("0" if k == 0 else f"{'−' if k < 0 else ''}{abs(k) if abs(k) > 1 else ''}π")
             + (" up" if k % 2 == 0 else " down") for k in ticks]
    return [k * math.pi for k in ticks], names


class StudyFigure(Figure):
    """A Figure that shows itself in Jupyter: IPython calls ``_repr_png_``, so no pyplot or
    backend is needed and the notebooks display what the functions return."""

    def _repr_png_(self) -> bytes:
        FigureCanvasAgg(self)
        buffer = io.BytesIO()
        self.savefig(buffer, format="png", dpi=SCREEN_DPI)
        return buffer.getvalue()


def remove_figure(out: str | Path) -> None:
    """Remove out.pdf and out.png where they are: a figure whose data is gone must not outlive it."""
    for fmt in FORMATS:
        Path(f"{out}.{fmt}").unlink(missing_ok=True)


def save_figure(figure: Figure, out: str | Path | None) -> Figure:
    """Write ``figure`` as out.pdf and out.png (atomically, without varying metadata)."""
    if out is None:
        return figure
    FigureCanvasAgg(figure)
    metadata = {"pdf": {"CreationDate": None, "ModDate": None, "Producer": None, "Creator": None},
                "png": {"Software": None}}
    for fmt in FORMATS:
        buffer = io.BytesIO()
        figure.savefig(buffer, format=fmt, metadata=metadata[fmt], dpi=PNG_DPI if fmt == "png" else None)
        data = buffer.getvalue()
        write_atomically(Path(f"{out}.{fmt}"), lambda handle, data=data: handle.write(data))
    return figure


MIN_SEEDS_FOR_BAND = 3
"""Fewer seeds than this get no band, and each seed is drawn instead: a band over one or two seeds would only
be their range drawn as if it were a spread."""


def _seed_curves(axis, x, per_seed: np.ndarray, colour: str, *, highlight: tuple[int, str] | None = None) -> None:
    """(S, T) curves of S seeds: from MIN_SEEDS_FOR_BAND seeds, their median and middle half (``_quartile_band``),
    which one seed's dip hardly moves, and with ``highlight`` (an index into the seeds, its legend label) that
    seed as a thin dark line of its own; below that, each seed's thin line and their mean."""
    if len(per_seed) >= MIN_SEEDS_FOR_BAND:
        _quartile_band(axis, x, per_seed, colour, "median of seeds", band_label="middle half of seeds")
        if highlight is not None:
            index, label = highlight
            axis.plot(x, per_seed[index], color="#222222", linewidth=0.6, alpha=0.8, label=label)
        return
    for index, seed in enumerate(per_seed):
        axis.plot(x, seed, color=colour, linewidth=0.6, alpha=0.45, label=None if index else "each seed")
    axis.plot(x, per_seed.mean(0), color=colour, linewidth=1.2, label="mean of seeds")


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over ``window`` entries along the last axis; the first ones average what exists."""
    cumulative = np.cumsum(values, axis=-1)
    shifted = np.concatenate([np.zeros_like(cumulative[..., :window]), cumulative[..., :-window]], axis=-1)
    counts = np.minimum(np.arange(1, values.shape[-1] + 1), window)
    return (cumulative - shifted[..., : values.shape[-1]]) / counts


def fit_learned_phase(axis, x: np.ndarray, per_seed: np.ndarray, fraction: float = 0.1,
                      keep: tuple[float, ...] = ()) -> None:
    """Fit the y-axis to the interquartile band of (S, T) curves after the first ``fraction`` of x, which holds
    their median: the early dip of the first evaluations (to −3000 undiscounted) would flatten everything after
    it. Each value of ``keep`` (a reference line's level, such as the optimum's) stays in view too."""
    late = x >= fraction * x.max()
    if late.sum() < 2:
        return
    quartiles = np.quantile(per_seed[:, late], [0.25, 0.75], axis=0)
    low, high = float(min([quartiles.min(), *keep])), float(max([quartiles.max(), *keep]))
    pad = 0.08 * (high - low) or 1.0
    axis.set_ylim(low - pad, high + pad)


MEDIAN_MIN_RUNS = 3
"""The fewest runs whose median a figure draws (``collapse_plot``, ``diagnostics_plot``): of two, a median is
their mean."""


FIT_MIN_EPISODES = 100
"""The shortest training whose learning curves fit their axes to the learned phase: a shorter run is all early
phase, and fitting would cut its curves off."""


def learning_curves(study: Study, variant: str, *, smooth_episodes: int = 10, optimum: dict | None = None,
                    seed: int | None = None, out=None) -> Figure:
    """Training and greedy-evaluation return against episode, discounted and undiscounted, over ``variant``'s
    seeds (``_seed_curves``); with ``seed`` that seed's own curves drawn thin, and with ``optimum``
    ({"discounted": …, "undiscounted": …}, the optimal controller's mean return on the same validation
    states) a dashed line at it on the greedy panels."""
    n = len(study.runs[variant])
    figure = StudyFigure(figsize=(7.0, 4.6), layout="constrained")  # a notebook's width; no paper figure
    axes = figure.subplots(2, 2, sharex=True)
    colour = VARIANT_COLOURS.get(variant, "#1b6ca8")
    episodes = np.arange(1, study.runs[variant][0].train_return.shape[0] + 1)
    highlight = None if seed is None else (study.seeds(variant).index(seed), f"seed {seed} alone (greedy panels)")
    fit = len(episodes) >= FIT_MIN_EPISODES
    for column, discounted in enumerate((True, False)):
        kind = "discounted" if discounted else "undiscounted"
        train = moving_average(study.stacked(variant, "train_discounted_return" if discounted else "train_return"),
                               smooth_episodes)  # (S, E)
        _seed_curves(axes[0, column], episodes, train, colour)  # one seed's training return is mostly noise
        axes[0, column].set_title(f"ε-greedy training, {kind}", fontsize=10)
        episodes_evaluated = study.eval_episodes(variant)
        greedy = study.eval_curve(variant, discounted=discounted)  # (S, V)
        _seed_curves(axes[1, column], episodes_evaluated, greedy, colour, highlight=highlight)
        if optimum is not None:
            axes[1, column].axhline(optimum[kind], color=VARIANT_COLOURS["optimal"], linestyle="--", linewidth=0.8,
                                    label="optimal controller, same states")
        if fit:  # the optimum's line in view: every table reads a score against it
            fit_learned_phase(axes[1, column], episodes_evaluated, greedy,
                              keep=() if optimum is None else (optimum[kind],))
            fit_learned_phase(axes[0, column], episodes, train)
        axes[1, column].set_title(f"greedy evaluation, {kind}", fontsize=10)
        axes[1, column].set_xlabel("training episode", fontsize=10)
    for axis in axes.flat:
        axis.set_ylabel("return", fontsize=10)
        axis.tick_params(labelsize=9)
        axis.grid(alpha=0.3)
    states = study.runs[variant][0].eval_return.shape[-1]
    fitted = "; axes fit the last 90% of training" if fit else ""
    # two short lines: on one, the longest variant's name ran off the figure
    figure.suptitle(f"{variant}, {n} seeds{fitted}\ntop: a {smooth_episodes}-episode moving mean; bottom: the "
                    f"greedy policy on {states} validation states", fontsize=10)
    figure.legend(*axes[1, 0].get_legend_handles_labels(), fontsize=9, loc="outside lower center", ncols=2,
                  frameon=False)
    return save_figure(figure, out)


MAPS_PER_ROW = 3
"""The most state maps side by side: more would shrink each below a readable size on a notebook's width."""


def _state_heatmap(values: np.ndarray | dict[str, np.ndarray], grid: StateGrid, *, title: str = "",
                   colour_label: str, cmap: str, norm=None, vmin=None, vmax=None, extend: str = "neither",
                   upright_colour: str = "white", out=None) -> Figure:
    """One map (n_thetadot, n_theta) titled ``title``, or a dict of them (title → map) side by side, in rows
    of at most :data:`MAPS_PER_ROW`, on one colour scale and one colour bar."""
    panels = values if isinstance(values, dict) else {title: values}
    columns = min(len(panels), MAPS_PER_ROW)
    rows = -(-len(panels) // columns)
    figure = StudyFigure(figsize=(3.5 if len(panels) == 1 else 3.0 * columns + 0.6, 2.6 * rows), layout="constrained")
    grid_axes = np.atleast_2d(figure.subplots(rows, columns, sharey=True, squeeze=False))
    for unused in grid_axes.flat[len(panels):]:
        unused.set_visible(False)
    axes = grid_axes.flat[:len(panels)]
    dtheta, dspeed = grid.theta[1] - grid.theta[0], grid.thetadot[1] - grid.thetadot[0]
    extent = (grid.theta[0] - dtheta / 2, grid.theta[-1] + dtheta / 2,
              grid.thetadot[0] - dspeed / 2, grid.thetadot[-1] + dspeed / 2)
    for axis, (name, panel) in zip(axes, panels.items()):
        image = axis.imshow(panel, origin="lower", extent=extent, aspect="auto", cmap=cmap, norm=norm,
                            vmin=vmin, vmax=vmax, interpolation="nearest")
        axis.axvline(0.0, color=upright_colour, linewidth=0.8, linestyle="--")  # upright: named on the axis too
        axis.set_xticks([-math.pi, -math.pi / 2, 0, math.pi / 2, math.pi],
                        ["−π\ndown", "−π/2", "0\nupright", "π/2", "π\ndown"])
        axis.set_xlabel(f"angle θ (rad), {UPRIGHT_NOTE}")
        axis.set_title(name, fontsize=TEXT_PT)
        print_style(axis)
    for axis in grid_axes[:, 0]:
        axis.set_ylabel("angular velocity θ̇ (rad/s)")
    colourbar = figure.colorbar(image, ax=list(axes), extend=extend)
    colourbar.set_label(colour_label, fontsize=TEXT_PT)
    colourbar.ax.tick_params(labelsize=SMALL_PT)
    return save_figure(figure, out)


NO_CHOICE_COLOUR = "#b0b0b0"
"""A torque map's colour for a state without a choice: a grey that neither end of the torque scale has."""


def policy_heatmap(torques: np.ndarray | dict[str, np.ndarray], grid: StateGrid, *, title: str = "",
                   max_torque: float = 5.0, out=None) -> Figure:
    """The greedy action's torque (N·m) over the state grid; torques (n_thetadot, n_theta), or several
    policies' (title → torques) side by side. A NaN, a state where the policy makes no choice (a tabular
    cell whose values are all equal), is drawn grey."""
    cmap = matplotlib.colormaps["coolwarm"].with_extremes(bad=NO_CHOICE_COLOUR)
    return _state_heatmap(torques, grid, title=title, colour_label="torque u (N·m)", cmap=cmap,
                          vmin=-max_torque, vmax=max_torque, out=out)


VALUE_SCALE = (-10.0, 20.0)
"""Every value map's colour scale, the same for every variant, Q-learning and V*, so that maps
compare: up to 1/(1 − γ) = 20 at the course's γ, the most a discounted return can be, and down to
−10, below which a state is about to spin; values beyond either end take its colour (the colour
bar's arrows), so an overestimate above 20 shows at the top."""


def value_heatmap(values: np.ndarray | dict[str, np.ndarray], grid: StateGrid, *, title: str = "",
                  scale: tuple[float, float] = VALUE_SCALE, out=None) -> Figure:
    """V(s) = max_a Q(s, a) over the state grid on the shared ``scale``; values (n_thetadot, n_theta), or
    several value functions' (title → values) side by side."""
    low, high = scale
    every = np.concatenate([np.ravel(v) for v in (values.values() if isinstance(values, dict) else [values])])
    extend = {(False, False): "neither", (True, False): "min", (False, True): "max", (True, True): "both"}[
        (bool(every.min() < low), bool(every.max() > high))]
    return _state_heatmap(values, grid, title=title, colour_label="V(s), discounted return", cmap="viridis",
                          vmin=low, vmax=high, extend=extend, out=out)


def visitation_heatmap(density: np.ndarray, grid: StateGrid, *, title: str, out=None) -> Figure:
    """Fraction of visited states per cell, on a log scale; density (n_thetadot, n_theta). Unvisited
    cells stay white, so the colour map ends in yellow rather than white, and the upright line is grey
    where the most visited cells lie under it."""
    positive = density[density > 0]
    norm = LogNorm(vmin=positive.min(), vmax=positive.max()) if positive.size else None
    return _state_heatmap(np.where(density > 0, density, np.nan), grid, title=title,
                          colour_label="fraction of visited states", cmap="plasma", norm=norm,
                          upright_colour="#555555", out=out)


def action_values_plot(values: dict[str, np.ndarray], torques: np.ndarray, *, bound: float, title: str,
                       optimum: dict[str, np.ndarray] | None = None, out=None) -> Figure:
    """Q(s, a) against the action's torque at a few named states, one panel each: ``values`` maps a state's name
    to its action values (A,); ``torques`` (A,) in N·m; ``optimum``, the same states' Q*(s, a) (A,), dotted. Each
    panel's y-axis fits its own state's values, so the differences between actions, which choose the action,
    stay visible where the states' levels differ by more than those differences. The pale line at ``bound`` =
    1/(1 − γ), above which a value can only be an overestimate, is drawn where it lies near the panel's values."""
    figure = StudyFigure(figsize=(2.3 * len(values) + 0.4, 2.6), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(values)))
    colour = "#1b6ca8"
    for axis, (name, q) in zip(axes, values.items()):
        axis.plot(torques, q, marker="o", markersize=2.5, linewidth=1.0, color=colour, label="learned Q(s, a)")
        best = int(np.argmax(q))
        axis.plot(torques[best], q[best], marker="*", markersize=7, color=colour, linestyle="none",
                  label="its greedy action")
        shown = [q] if optimum is None else [q, optimum[name]]
        if optimum is not None:
            axis.plot(torques, optimum[name], linestyle=":", linewidth=1.6, color=VARIANT_COLOURS["optimal"],
                      label="the optimum's Q*", zorder=3)  # above the bound's line, which the upright Q* lies on
        low, high = float(np.min(shown)), float(np.max(shown))
        if bound <= high + 0.5 * max(high - low, 1.0):  # near enough to be read against, not squashing the rest
            _bound_line(axis, bound)
        axis.set_title(name, fontsize=TEXT_PT)
        axis.set_xlabel("torque u (N·m)")
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("Q(s, a)")
    print_style(*axes)
    figure.suptitle(title, fontsize=TEXT_PT)
    handles = {text: handle for axis in axes for handle, text in zip(*axis.get_legend_handles_labels())}
    figure.legend(handles.values(), handles.keys(), fontsize=SMALL_PT, loc="outside lower center",
                  ncols=len(handles), frameon=False)
    return save_figure(figure, out)


def _bound_line(axis, bound: float) -> None:
    """A wide pale line at ``bound`` = 1/(1 − γ), the most a discounted return can be, behind the curves: the
    upright state's Q* lies on it, and a thin line under a dotted one would vanish."""
    axis.axhline(bound, color="#cccccc", linewidth=4.0, label="1/(1 − γ)", zorder=0)


def value_estimates_plot(episodes: np.ndarray, expected: np.ndarray, earned: np.ndarray, *, variant: str,
                         bound: float, optimum: float | None = None, out=None) -> Figure:
    """What the network expects against what its greedy policy gets, over training (van Hasselt et al. 2016,
    Fig. 3): at each of the evaluations after ``episodes`` (V,), ``expected`` (S, V), each seed's mean over the
    validation states of max_a Q(s₀, a), and ``earned`` (S, V), the discounted return its greedy policy then
    earned from them; the median and interquartile band over seeds of each. A pale line at ``bound`` =
    1/(1 − γ), which no value can exceed, and a dotted one at ``optimum``, the optimal controller's mean
    discounted return on the same states."""
    figure = StudyFigure(figsize=(3.5, 2.5), layout="constrained")
    axis = figure.subplots()
    colour = VARIANT_COLOURS.get(variant, "#1b6ca8")
    _quartile_band(axis, episodes, expected, colour, "expected: max Q(s₀, a)")
    _quartile_band(axis, episodes, earned, "#777777", "earned: discounted return")
    _bound_line(axis, bound)
    if optimum is not None:
        axis.axhline(optimum, color=VARIANT_COLOURS["optimal"], linestyle=":", linewidth=1.0,
                     label="the optimum's return")
    fit_learned_phase(axis, episodes, np.concatenate([expected, earned]),
                      keep=(bound,) if optimum is None else (bound, optimum))
    axis.set_xlabel("training episode")
    axis.set_ylabel("value of the validation states")
    axis.set_title(f"{variant}: median and middle half of {len(expected)} seeds;\naxes fit the last 90% of "
                   "training", fontsize=TEXT_PT)
    axis.grid(alpha=0.3)
    print_style(axis)
    figure.legend(fontsize=SMALL_PT, loc="outside lower center", ncols=2, frameon=False)
    return save_figure(figure, out)


def trajectory_plot(rollout: Rollouts, index: int = 0, *, title: str,
                    pendulum: PendulumConfig = PendulumConfig(), out=None) -> Figure:
    """θ, θ̇, torque and reward against time for episode ``index`` of ``rollout``."""
    figure = StudyFigure(figsize=(3.5, 3.8), layout="constrained")
    axes = figure.subplots(4, 1, sharex=True)
    steps = rollout.actions.shape[1]
    time = np.arange(steps + 1) * pendulum.dt
    theta = unwrapped_angle(rollout.states[index, :, 0])  # (steps + 1,) one stroke through the bottom
    axes[0].plot(time, theta, color="#1b6ca8")
    low, high = min(-math.pi, theta.min()) - 0.05 * math.pi, max(math.pi, theta.max()) + 0.05 * math.pi
    uprights = range(math.ceil(low / (2 * math.pi)), math.floor(high / (2 * math.pi)) + 1)  # turns in view
    for count, turn in enumerate(uprights):
        axes[0].axhspan(2 * math.pi * turn - pendulum.upright_angle, 2 * math.pi * turn + pendulum.upright_angle,
                        color="#2a9d4b", alpha=0.15, label=None if count else "upright zone (+1 reward)")
    axes[0].set_ylabel("θ (rad)")
    axes[0].set_ylim(low, high)
    axes[0].set_yticks(*angle_ticks(low, high))
    axes[1].plot(time, rollout.states[index, :, 1], color="#1b6ca8")
    axes[1].axhline(pendulum.max_speed, color="#c0392b", linewidth=0.8, linestyle="--",
                    label=f"|θ̇| > {numbers.setting(pendulum.max_speed)}: −100 reward")
    axes[1].axhline(-pendulum.max_speed, color="#c0392b", linewidth=0.8, linestyle="--")
    axes[1].set_ylabel("θ̇ (rad/s)")
    axes[2].step(time[:-1], rollout.torques(pendulum)[index], where="post", color="#e07b00")
    axes[2].set_ylabel("torque u (N·m)")
    axes[2].set_ylim(-1.1 * pendulum.max_torque, 1.1 * pendulum.max_torque)  # the whole range: a constant looks flat
    rewards = rollout.rewards[index]
    axes[3].step(time[1:], rewards, where="pre", color="#7d3c98")
    low, high = min(0.0, float(rewards.min())), max(1.0, float(rewards.max()))  # 0 and +1 always in view
    axes[3].set_ylim(low - 0.1 * (high - low), high + 0.1 * (high - low))  # an all-zero episode reads as 0, not ±0.05
    axes[3].set_ylabel("reward")
    axes[3].set_xlabel("time (s)")
    for axis in axes:
        axis.grid(alpha=0.3)
    print_style(*axes)
    axes[0].set_title(title if len(title) <= 48 else title.replace(": ", ":\n", 1), fontsize=TEXT_PT)  # fits 3.5 in
    handles, labels = (sum(parts, []) for parts in zip(*(axis.get_legend_handles_labels() for axis in axes[:2])))
    figure.legend(handles, labels, loc="outside lower center", fontsize=SMALL_PT, ncols=2,
                  frameon=False)  # below the axes: neither on the traces nor on the title
    return save_figure(figure, out)


ANIMATION_DPI = 110
"""A panel of 330 × 374 px: at 80 dpi (240 × 272) readers of the notebooks found the animations small."""


def pendulum_animation(rollouts: Rollouts | dict[str, Rollouts], path: str | Path, index: int = 0, *,
                       title: str = "", pendulum: PendulumConfig = PendulumConfig()) -> Path:
    """An animated GIF of episode ``index``: the rod drawn with θ = 0 pointing up, real-time speed. One
    panel, titled ``title``, for one Rollouts; for a dict of them (name → Rollouts, e.g. the four
    variants from the same start state) one panel each, two to a row, played in step. The upright
    zone is shaded; each panel's time, torque and reward so far are written below the pendulum, where
    the bob never reaches."""
    panels = rollouts if isinstance(rollouts, dict) else {title: rollouts}
    columns = 1 if len(panels) == 1 else 2
    rows = math.ceil(len(panels) / columns)
    figure = Figure(figsize=(3.0 * columns, 3.4 * rows), dpi=ANIMATION_DPI)
    FigureCanvasAgg(figure)
    axes = figure.subplots(rows, columns, squeeze=False).ravel()
    drawn = []
    for axis, (name, rollout) in zip(axes, panels.items()):
        axis.set_xlim(-1.2, 1.2)
        axis.set_ylim(-1.75, 1.2)
        axis.set_aspect("equal")
        axis.plot([0.0], [0.0], "o", color="#222222")
        (rod,) = axis.plot([], [], "-", color="#1b6ca8", linewidth=3)
        (bob,) = axis.plot([], [], "o", color="#c0392b", markersize=10)
        half = math.degrees(pendulum.upright_angle)  # the upright zone, where a step earns +1
        axis.add_patch(Wedge((0.0, 0.0), 1.15, 90 - half, 90 + half, color="#2a9d4b", alpha=0.2, linewidth=0))
        label = axis.text(0.0, -1.25, "", fontsize=8, ha="center", va="top")
        axis.set_title(name, fontsize=8)
        drawn.append((rod, bob, label, rollout.states[index], rollout.torques(pendulum)[index],
                      np.concatenate([[0.0], np.cumsum(rollout.rewards[index])])))
    for axis in axes:
        axis.axis("off")

    def draw(frame):
        for rod, bob, label, states, torques, earned in drawn:
            step = min(frame, len(states) - 1)
            x, y = math.sin(states[step, 0]), math.cos(states[step, 0])
            rod.set_data([0.0, x], [0.0, y])
            bob.set_data([x], [y])
            torque = numbers.signed(torques[min(step, len(torques) - 1)])
            label.set_text(f"t = {numbers.plain(step * pendulum.dt, 1)} s   u = {torque} N·m\n"
                           f"reward so far {numbers.plain(earned[step] + 0.0, 0)}")  # + 0.0: no −0
        return [artist for panel in drawn for artist in panel[:3]]

    frames = _blitted_frames(figure, draw, max(len(panel[3]) for panel in drawn))
    gif = io.BytesIO()  # as matplotlib's PillowWriter saves its frames
    frames[0].save(gif, format="GIF", save_all=True, append_images=frames[1:],
                   duration=int(1000 / round(1 / pendulum.dt)), loop=0)
    path = Path(path)
    write_atomically(path, lambda handle: handle.write(gif.getvalue()))
    return path


def _blitted_frames(figure: Figure, draw, count: int) -> list:
    """Frames 0 … count − 1 as RGB images: the figure without the artists ``draw(frame)`` moves is
    drawn once, then each frame restores it and draws only those artists (blitting), where a full
    draw of every frame costs several times as much. The frames are those full draws wherever the
    moving artists lie above every static artist they cross, as the pendulum's do."""
    from PIL import Image

    moving = draw(0)
    for artist in moving:
        artist.set_animated(True)  # left out of the full draw, so the background holds none of them
    canvas = figure.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(figure.bbox)
    frames = []
    for frame in range(count):
        canvas.restore_region(background)
        for artist in draw(frame):
            figure.draw_artist(artist)
        frames.append(Image.frombuffer("RGBA", canvas.get_width_height(), bytes(canvas.buffer_rgba()), "raw", "RGBA",
                                       0, 1).convert("RGB"))  # opaque: RGB quantises to the GIF's palette better
    return frames


def _quartile_band(axis, x, per_seed: np.ndarray, colour: str, label: str, *, band_label: str | None = None) -> None:
    """Median line (``label``) and interquartile band (``band_label``, unnamed by default) of (S, T) scores: a
    collapsed run moves neither much, where it pulls a mean down and widens a ±1σ band on both sides."""
    low, median, high = np.quantile(per_seed, [0.25, 0.5, 0.75], axis=0)
    axis.fill_between(x, low, high, color=colour, alpha=0.25, linewidth=0, label=band_label)
    axis.plot(x, median, color=colour, linewidth=1.2, label=label)


def loss_curves(study: Study, variant: str, *, smooth_episodes: int = 10, out=None) -> Figure:
    """The mean TD loss of each episode's updates against episode, on a log scale: the median and
    interquartile band over ``variant``'s seeds of a ``smooth_episodes`` moving mean, with every
    other variant's median behind it, each in its variant's colour and a dash of its own named in the legend.
    Episodes before learning starts (NaN) are left out."""
    figure = StudyFigure(figsize=(3.5, 2.7), layout="constrained")
    axis = figure.subplots()
    dashes = iter(["--", ":", "-.", (0, (5, 1, 1, 1, 1, 1))])
    for group in study.groups:
        loss = study.stacked(group, "loss")  # (S, E)
        learned = ~np.isnan(loss).any(0)
        episodes = np.arange(1, loss.shape[1] + 1)[learned]
        smoothed = moving_average(loss[:, learned], smooth_episodes)
        if group == variant:
            _quartile_band(axis, episodes, smoothed, VARIANT_COLOURS.get(group, "#1b6ca8"), group)
        else:
            # each in its own variant's colour (as in 07's figures), pale and dashed behind this variant's band
            axis.plot(episodes, np.median(smoothed, 0), color=VARIANT_COLOURS.get(group, "#999999"), alpha=0.7,
                      linewidth=0.9, zorder=0, linestyle=next(dashes, "-"), label=f"{group}, median")
    axis.set_yscale("log")
    axis.set_xlabel("training episode")
    axis.set_ylabel("mean TD loss")
    axis.set_title(f"{variant}: TD loss, {smooth_episodes}-episode mean\nmedian and interquartile band of "
                   f"{len(study.runs[variant])} seeds", fontsize=TEXT_PT)
    axis.grid(alpha=0.3, which="both")
    print_style(axis)
    figure.legend(fontsize=SMALL_PT, loc="outside lower center", ncols=2, frameon=False)
    return save_figure(figure, out)


def ablation_plot(study: Study, *, baselines: Study | None = None, optimum: dict | None = None,
                  title: str = "Ablation", labels: dict[str, str] | None = None, out=None) -> Figure:
    """Small multiples: one panel per variant of its discounted greedy validation return, median
    and interquartile range over seeds, beside every other variant's median (thin grey).

    ``baselines`` is a study of baseline runs (tabular Q-learning's), drawn in every panel as its
    median, which is not let set the axis; ``optimum`` maps 'discounted' to the optimal
    controller's return, a dashed line. ``labels`` names variants (default: their names).
    """
    labels = labels or {}
    variants = study.groups
    figure = StudyFigure(figsize=(7.0, 2.3), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(variants), sharey=True))
    curves = {v: study.eval_curve(v, discounted=True) for v in variants}
    episodes = {v: study.eval_episodes(v) for v in variants}
    late = [np.quantile(curves[v], [0.25, 0.75], axis=0)[:, episodes[v] >= 0.1 * episodes[v].max()]
            for v in variants]  # the axis fits the DQN variants' quartiles over the last 90% of training
    bottom, top = min(float(q.min()) for q in late), max(float(q.max()) for q in late)
    if optimum is not None:
        top = max(top, optimum["discounted"])
    for axis, variant in zip(axes, variants):
        for other in variants:
            if other != variant:
                axis.plot(episodes[other], np.median(curves[other], axis=0), color="#bbbbbb", linewidth=0.6)
        if baselines is not None:
            for baseline in baselines.groups:
                axis.plot(baselines.eval_episodes(baseline), np.median(baselines.eval_curve(baseline, discounted=True),
                                                                       axis=0),
                          color=VARIANT_COLOURS.get(baseline, "#555555"), linewidth=0.8, linestyle=":",
                          label=f"{labels.get(baseline, baseline)} (median)")
        _quartile_band(axis, episodes[variant], curves[variant], VARIANT_COLOURS.get(variant, "#555555"),
                       "median, interquartile range")
        if optimum is not None:
            axis.axhline(optimum["discounted"], color=VARIANT_COLOURS["optimal"], linestyle="--", linewidth=0.9,
                         label="optimal controller")
        axis.set_title(f"{labels.get(variant, variant)} ({len(study.runs[variant])} seeds)", fontsize=TEXT_PT)
        axis.set_xlabel("training episode")
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("validation return (discounted)")
    axes[0].set_ylim(bottom - 0.1 * (top - bottom), top + 0.1 * (top - bottom))
    print_style(*axes)
    handles, names = axes[0].get_legend_handles_labels()
    handles.append(Line2D([], [], color="#bbbbbb", linewidth=0.6))
    names.append("the other panel's median" if len(variants) == 2 else "the other panels' medians")
    figure.legend(handles, names, fontsize=SMALL_PT, loc="outside lower center", ncols=len(handles))
    return save_figure(figure, out)


def share_of_optimum_plot(shares: dict[str, np.ndarray], *, target: float, labels: dict[str, str] | None = None,
                          colours: dict[str, str] | None = None, xlabel: str = "share of the optimum",
                          row_height: float = 0.3, width: float = 3.5, out=None) -> Figure:
    """Per row, each seed's share of the optimum (dots) and their mean with its 95% t-interval (bar);
    ``shares`` maps a name to per-seed shares (S,), drawn top to bottom; a dashed line at ``target``.
    ``width`` in inches: a column's by default, more where long row labels would squeeze the axes."""
    from .statistics import t_interval

    labels, colours = labels or {}, colours or {}
    figure = StudyFigure(figsize=(width, row_height * len(shares) + 0.8), layout="constrained")
    axis = figure.subplots()
    for row, (name, values) in enumerate(shares.items()):
        values = np.asarray(values, dtype=np.float64)
        colour = colours.get(name, "#555555")
        low, high = t_interval(values) if len(values) > 1 else (values.mean(), values.mean())
        axis.scatter(values, np.full(len(values), -row + 0.18), s=5, color=colour, alpha=0.6, linewidths=0)
        axis.errorbar(values.mean(), -row, xerr=[[values.mean() - low], [high - values.mean()]], color=colour,
                      marker="o", markersize=3, capsize=2, linewidth=1.2)
    axis.axvline(target, color=VARIANT_COLOURS["optimal"], linestyle="--", linewidth=0.8,
                 label=f"{100 * target:.0f}% of the optimum")
    axis.set_yticks([-row for row in range(len(shares))], [labels.get(name, name) for name in shares])
    axis.set_ylim(-len(shares) + 0.5, 0.6)
    axis.xaxis.set_major_formatter(lambda value, _: f"{100 * value:.0f}%")
    axis.set_xlabel(xlabel, loc="right")  # long row labels leave the axes narrow: keep the label inside
    axis.grid(alpha=0.3, axis="x")
    print_style(axis)
    figure.legend(fontsize=SMALL_PT, loc="outside lower center")  # off the data
    return save_figure(figure, out)


def levels_plot(scores: dict[str, np.ndarray], *, claimed: dict[str, float], margin: float, optimum: float,
                target_share: float, labels: dict[str, str] | None = None, out=None) -> Figure:
    """Phase 2's levels: per arm (rows, top to bottom), each seed's final score (dots) and their mean
    with its 95% t-interval, the band [x − margin, x + margin] of the level ``claimed`` for it (the
    course's "roughly x"), the optimum (dashed) and ``target_share`` of it (dotted). ``scores`` maps
    an arm to its per-seed final scores (S,)."""
    from .statistics import t_interval

    labels = labels or {}
    figure = StudyFigure(figsize=(3.5, 0.32 * len(scores) + 0.9), layout="constrained")
    axis = figure.subplots()
    for row, (name, values) in enumerate(scores.items()):
        values = np.asarray(values, dtype=np.float64)
        colour = VARIANT_COLOURS.get(name, "#555555")
        if name in claimed:
            axis.fill_betweenx([-row - 0.35, -row + 0.35], claimed[name] - margin, claimed[name] + margin,
                               color=colour, alpha=0.15, linewidth=0)
        low, high = t_interval(values) if len(values) > 1 else (values.mean(), values.mean())
        axis.scatter(values, np.full(len(values), -row + 0.2), s=5, color=colour, alpha=0.6, linewidths=0)
        axis.errorbar(values.mean(), -row, xerr=[[values.mean() - low], [high - values.mean()]], color=colour,
                      marker="o", markersize=3, capsize=2, linewidth=1.2)
    axis.fill_between([], [], color="#999999", alpha=0.3, linewidth=0, label="the course's level ± δ")
    axis.axvline(optimum, color=VARIANT_COLOURS["optimal"], linestyle="--", linewidth=0.8, label="the optimum")
    axis.axvline(target_share * optimum, color=VARIANT_COLOURS["optimal"], linestyle=":", linewidth=0.8,
                 label=f"{100 * target_share:.0f}% of it")
    # the axis fits the bulk of the runs and the bands; a collapsed run far below is counted at the edge
    every = np.concatenate([np.asarray(v, dtype=np.float64) for v in scores.values()])
    left = min(float(np.quantile(every, 0.05)), *(value - margin for value in claimed.values())) - 0.5
    axis.set_xlim(left, max(optimum, *(value + margin for value in claimed.values())) + 0.3)
    for row, values in enumerate(scores.values()):
        beyond = int((np.asarray(values) < left).sum())
        if beyond:  # below the row's dots and bar, at the left edge
            axis.annotate(f"← {beyond} more below {left:.1f}", (left, -row - 0.3), xytext=(2, 0),
                          textcoords="offset points", va="center", fontsize=SMALL_PT)
    axis.set_yticks([-row for row in range(len(scores))], [labels.get(name, name) for name in scores])
    axis.set_ylim(-len(scores) + 0.5, 0.6)
    axis.set_xlabel("final score (discounted return on the test states)")
    axis.grid(alpha=0.3, axis="x")
    print_style(axis)
    figure.legend(fontsize=SMALL_PT, loc="outside lower center", ncols=3)  # off the data
    return save_figure(figure, out)


def performance_profile_plot(scores: dict[str, np.ndarray], *, optimum: float | None = None,
                             xlabel: str = "final discounted return on the test states", out=None) -> Figure:
    """The fraction of runs whose score exceeds τ, per variant (Agarwal et al. 2021), with a
    95% bootstrap band over seeds; ``scores`` maps a name to its per-seed scores (S,)."""
    from .statistics import performance_profile, resample

    every = np.concatenate(list(scores.values()))
    high = max(float(every.max()), optimum or -np.inf)
    thresholds = np.linspace(float(every.min()) - 0.05 * (high - every.min()), high, 300)
    figure = StudyFigure(figsize=(3.5, 2.6), layout="constrained")
    axis = figure.subplots()
    for name, values in scores.items():
        values = np.asarray(values, dtype=np.float64)
        colour = VARIANT_COLOURS.get(name, "#555555")
        bands = np.quantile(performance_profile(resample(values), thresholds), [0.025, 0.975], axis=0)
        axis.fill_between(thresholds, bands[0], bands[1], color=colour, alpha=0.2, linewidth=0, step="post")
        axis.step(thresholds, performance_profile(values, thresholds), where="post", color=colour,
                  label=f"{name} ({len(values)} seeds)")
    if optimum is not None:
        axis.axvline(optimum, color=VARIANT_COLOURS["optimal"], linestyle="--", linewidth=1.0,
                     label="optimal controller")
    axis.set_xlabel(xlabel)
    axis.set_ylabel("fraction of runs with score > τ")
    print_style(axis)
    axis.grid(alpha=0.3)
    figure.legend(fontsize=SMALL_PT, loc="outside lower center", ncols=2)  # off the curves
    return save_figure(figure, out)


def sensitivity_plot(fields: list[str], cells: list, field: str, *, out=None) -> Figure:
    """Score against the values of ``field``: one line per variant and per value of the other
    swept fields, mean over seeds with its 95% t-interval (``cells`` from analysis.sensitivity)."""
    others = [f for f in fields if f != field]
    lines: dict[tuple, list] = {}
    for cell in cells:
        values = dict(cell.overrides)
        lines.setdefault((cell.variant, tuple(values[f] for f in others)), []).append((values[field], cell.summary))
    figure = StudyFigure(figsize=(3.5, 2.4 + 0.13 * len(lines)), layout="constrained")  # room for the legend
    axis = figure.subplots()
    styles = ["-", "--", ":", "-."]
    for (variant, rest), points in lines.items():
        points.sort(key=lambda point: point[0])
        x = np.array([value for value, _ in points], dtype=np.float64)
        mean = np.array([s.mean for _, s in points])
        error = np.array([[s.mean - s.ci_low for _, s in points], [s.ci_high - s.mean for _, s in points]])
        label = variant + "".join(f", {name}={value:g}" for name, value in zip(others, rest))
        style = styles[sorted({r for (v, r) in lines if v == variant}).index(rest) % len(styles)]
        axis.errorbar(x, mean, yerr=error, color=VARIANT_COLOURS.get(variant, "#555555"), linestyle=style,
                      marker="o", markersize=3, capsize=2, linewidth=1.0, label=label)
    values = sorted({dict(cell.overrides)[field] for cell in cells})
    if all(isinstance(v, int | float) for v in values):
        if min(values) > 0 and max(values) / min(values) >= 3:
            axis.set_xscale("log")
        axis.set_xticks(values, [f"{v:g}" for v in values])
        axis.minorticks_off()
    axis.set_xlabel(field)
    axis.set_ylabel("final discounted return (test states)")
    axis.grid(alpha=0.3)
    print_style(axis)
    figure.legend(fontsize=SMALL_PT, loc="outside lower center")  # off the lines
    axis.set_title(f"sensitivity to {field}: mean over seeds, 95% CI", fontsize=TEXT_PT)
    return save_figure(figure, out)


def epsilon_schedule_plot(config, *, steps: int | None = None, out=None) -> Figure:
    """ε against the environment step for ``config``'s schedule."""
    from ..agent.schedules import epsilon_at

    steps = steps or config.episodes * 100
    x = np.arange(0, steps + 1, max(1, steps // 500))
    figure = StudyFigure(figsize=(5.0, 2.6), layout="constrained")
    axis = figure.subplots()
    axis.plot(x, [epsilon_at(int(step), config) for step in x], color="#1b6ca8")
    axis.set_xlabel("environment step")
    axis.set_ylabel("exploration rate ε")
    axis.set_title(f"{config.epsilon_schedule} ε schedule", fontsize=10)
    axis.grid(alpha=0.3)
    return save_figure(figure, out)


def batch_states_plot(batches: dict[str, tuple[np.ndarray, np.ndarray]], *, out=None) -> Figure:
    """Where one minibatch's states lie, a panel per batch on shared axes: ``batches`` maps a name to the
    batch's states (B, 2), (θ, θ̇), and the episode each came from (B,); each point is coloured by its
    episode, and the panel's title counts the episodes."""
    figure = StudyFigure(figsize=(3.0 * len(batches) + 0.4, 3.0), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(batches), sharex=True, sharey=True))
    for axis, (name, (states, episodes)) in zip(axes, batches.items()):
        axis.scatter(states[:, 0], states[:, 1], c=episodes % 10, cmap="tab10", vmin=0, vmax=9, s=9, linewidths=0)
        count = len(np.unique(episodes))
        axis.set_title(f"{name}\n{count} episode{'s' * (count != 1)} in {len(states)} draws", fontsize=10)
        axis.set_xlabel("θ (rad; 0 upright, ±π down)")
        axis.set_xlim(-np.pi, np.pi)
        axis.grid(alpha=0.3)
    axes[0].set_ylabel("θ̇ (rad/s)")
    return save_figure(figure, out)


def bootstrap_plot(draws: np.ndarray, estimate: float, interval: tuple[float, float], *, xlabel: str,
                   out=None) -> Figure:
    """The bootstrap's resampled estimates (B,) as a histogram, with the estimate from the runs themselves
    (solid), the 95% percentile interval (the band between its 2.5th and 97.5th percentiles) and 0 (dashed):
    the p-value is the share of draws on the far side of 0."""
    figure = StudyFigure(figsize=(6.5, 2.6), layout="constrained")
    axis = figure.subplots()
    axis.axvspan(*interval, color=DECIDED_COLOURS["helps"], alpha=0.15, label="95% interval")
    axis.hist(draws, bins=60, color=VARIANT_COLOURS["standard"], alpha=0.8, label=f"{len(draws):,} resamples")
    axis.axvline(estimate, color=VARIANT_COLOURS["optimal"], linewidth=1.2, label="estimate from the runs")
    axis.axvline(0.0, color=DECIDED_COLOURS["hurts"], linewidth=1.2, linestyle="--", label="no effect")
    axis.set_xlabel(xlabel, fontsize=10)
    axis.set_ylabel("resamples", fontsize=10)
    axis.tick_params(labelsize=9)
    axis.grid(alpha=0.3)
    figure.legend(fontsize=9, loc="outside right upper", frameon=False)
    return save_figure(figure, out)


def effects_plot(effects: list[dict], *, titles: dict[str, str], out=None) -> Figure:
    """Small multiples, one panel per response: each factor's main effect (dot) with its 95%
    interval (bar), coloured by its Holm-adjusted verdict, and a line at 0.

    ``effects``: entries of ``analysis.gap_study.main_effects`` ({label, score, estimate, ci95, verdict});
    ``titles``: response → its panel's title, in panel order.
    """
    figure = StudyFigure(figsize=(7.0, 1.9), layout="constrained")
    axes = np.atleast_1d(figure.subplots(1, len(titles), sharey=True))
    for axis, (response, title) in zip(axes, titles.items()):
        mine = [entry for entry in effects if entry["score"] == response]
        for row, entry in enumerate(mine):
            low, high = entry["ci95"]
            colour = DECIDED_COLOURS[entry["verdict"]]
            axis.errorbar(entry["estimate"], -row, xerr=[[entry["estimate"] - low], [high - entry["estimate"]]],
                          color=colour, marker="o", markersize=3, capsize=2, linewidth=1.2)
        axis.axvline(0.0, color=VARIANT_COLOURS["optimal"], linewidth=0.8)
        axis.set_yticks([-row for row in range(len(mine))], [entry["label"] for entry in mine])
        axis.set_ylim(-len(mine) + 0.5, 0.5)
        axis.set_title(title, fontsize=TEXT_PT)
        axis.set_xlabel("effect (+ level − course level)")
        axis.grid(alpha=0.3, axis="x")
        print_style(axis)
    handles = [axes[0].plot([], [], color=colour, marker="o", markersize=3, linestyle="", label=verdict)[0]
               for verdict, colour in DECIDED_COLOURS.items()]
    figure.legend(handles=handles, fontsize=SMALL_PT, loc="outside lower center", ncols=len(handles),
                  title="Holm-adjusted verdict", title_fontsize=SMALL_PT)
    return save_figure(figure, out)


def _thin_alpha(lines: int, most: float) -> float:
    """The opacity of one of ``lines`` thin curves drawn together: ``most`` for a few, fainter for many, so
    that a dozen overlapping curves do not fill the panel with one colour and the medians over them read."""
    return float(min(most, max(0.15, 3.0 / max(int(lines), 1))))


def collapse_plot(panels: list[dict], *, optimum: float | None = None, out=None) -> Figure:
    """Every run's validation curve, one panel per group: runs that kept their policy in grey,
    collapsed runs in red with a cross where their validation score left their best for good. Where a
    group holds MEDIAN_MIN_RUNS runs or more, its median is drawn bold over its thin lines, so a panel
    of many red lines still reads as two curves.

    Each panel: {title, episodes (V,), curves (S, V) validation scores, collapsed (S,) bool,
    collapse_episodes: per collapsed run, in order, its collapse episode or None}.
    """
    figure = StudyFigure(figsize=(3.5, 1.2 + 1.5 * len(panels)), layout="constrained")
    axes = np.atleast_1d(figure.subplots(len(panels), 1, sharex=True))
    colour = "#c0392b"  # one for every collapsed run: a dozen hues could not be told apart, nor need be
    for axis, panel in zip(axes, panels):
        episodes, curves, collapsed = panel["episodes"], panel["curves"], np.asarray(panel["collapsed"])
        kept_alpha, collapsed_alpha = _thin_alpha((~collapsed).sum(), 0.6), _thin_alpha(collapsed.sum(), 0.5)
        for curve in curves[~collapsed]:
            axis.plot(episodes, curve, color="#999999", linewidth=0.5, alpha=kept_alpha)
        marked = []  # the crosses' returns, which the axis keeps in view
        for curve, episode in zip(curves[collapsed], panel["collapse_episodes"]):
            axis.plot(episodes, curve, color=colour, linewidth=0.5, alpha=collapsed_alpha)
            if episode is not None:
                at = int(np.flatnonzero(episodes == episode)[0])
                axis.plot(episode, curve[at], marker="x", color=colour, markersize=4, zorder=5)  # above every curve
                marked.append(float(curve[at]))
        for runs, shade in ((curves[~collapsed], "#555555"), (curves[collapsed], colour)):
            if len(runs) >= MEDIAN_MIN_RUNS:
                axis.plot(episodes, np.median(runs, 0), color=shade, linewidth=1.6, zorder=4)
        if optimum is not None:
            axis.axhline(optimum, color=VARIANT_COLOURS["optimal"], linestyle="--", linewidth=0.8)
        late = curves[:, episodes >= 0.1 * episodes.max()]
        top = max(float(late.max()), optimum if optimum is not None else -np.inf)
        # the lowest 5% of the late points (single deep dips) may leave the axes; no cross does
        bottom = min([float(np.quantile(late, 0.05)), *marked])
        axis.set_ylim(bottom - 0.05 * (top - bottom), top + 0.08 * (top - bottom))
        axis.set_title(f"{panel['title']}: {int(collapsed.sum())} of {len(collapsed)} collapsed", fontsize=TEXT_PT)
        axis.set_ylabel("validation return")
        axis.grid(alpha=0.3)
    axes[-1].set_xlabel("training episode")
    print_style(*axes)
    handles = [Line2D([], [], color="#999999", linewidth=0.5, label="ends within Δ of its best"),
               Line2D([], [], color=colour, marker="x", linewidth=0.6, label="ends > Δ below"),
               Line2D([], [], color="#555555", linewidth=1.6, label="each group's median")]
    if optimum is not None:
        handles.append(Line2D([], [], color=VARIANT_COLOURS["optimal"], linestyle="--",
                                               linewidth=0.8, label="optimal controller"))
    figure.legend(handles=handles, fontsize=SMALL_PT, loc="outside lower center", ncols=2, columnspacing=1.0,
                  handlelength=1.5)  # off the curves
    return save_figure(figure, out)


DIAGNOSTIC_LABELS = {"validation": "validation return", "greedy_value": "greedy value max Q", "td_loss": "TD loss",
                     "parameter_norm": "weights' L2 norm", "spin_share": "greedy steps\nspinning (%)",
                     "train_spin_share": "training steps\nspinning (%)"}
"""The y-axis label of each collapse diagnostic (analysis.diagnostics.SERIES)."""


def _aligned_runs(axis, x: np.ndarray, values: np.ndarray, colour: str, *, banded: bool) -> None:
    """One variant's collapsed runs of one diagnostic, (runs, offsets) aligned on their collapses at ``x``: each run
    a thin line, or with ``banded`` their interquartile band, and from MEDIAN_MIN_RUNS runs their median, thick,
    where that many runs reach."""
    if not banded:
        for row in values:
            axis.plot(x, row, color=colour, linewidth=0.4, alpha=0.35)
    if len(values) < MEDIAN_MIN_RUNS:
        return
    enough = np.isfinite(values).sum(0) >= MEDIAN_MIN_RUNS  # offsets past most runs' ends have no median
    median = np.nanmedian(np.where(enough, values, 0.0), axis=0)
    axis.plot(x, np.where(enough, median, np.nan), color=colour, linewidth=1.2)
    if banded:  # on the screen, a band in place of a dozen thin lines
        low, high = np.nanquantile(np.where(enough, values, 0.0), [0.25, 0.75], axis=0)
        axis.fill_between(x, np.where(enough, low, np.nan), np.where(enough, high, np.nan), color=colour, alpha=0.2,
                          linewidth=0)


def diagnostics_plot(diagnostics: dict[str, dict], *, every: int, optimum: float | None = None, span: int = 20,
                     wide: bool = False, out=None) -> Figure:
    """Each collapse diagnostic around each collapse: one panel per series, every collapsed run of
    each variant a thin line aligned on its collapse, the variant's median a thick one (3 runs or more).

    Args:
        diagnostics: variant → ``analysis.diagnostics.group_diagnostics``'s entry.
        every: episodes between evaluations, for the x axis.
        optimum: the optimal controller's mean discounted return on the validation states,
            drawn on the return's and the greedy value's panels.
        span: evaluations shown on each side of the collapse.
        wide: the six panels in two rows of three across a page or a notebook (7 in), rather than in
            three rows of two down the report's column (3.5 in).
    """
    from .diagnostics import SERIES, aligned

    figure = StudyFigure(figsize=(7.0, 3.2) if wide else (3.5, 4.2), layout="constrained")
    grid = figure.subplots(*((2, 3) if wide else (3, 2)), sharex=True).ravel()
    handles = []
    for axis, name in zip(grid, SERIES):
        for variant, entry in diagnostics.items():
            offsets, values = aligned(entry, name, span)
            if not len(values):
                continue
            values = 100 * values if name.endswith("spin_share") else values
            colour = VARIANT_COLOURS.get(variant, "#555555")
            _aligned_runs(axis, offsets * every, values, colour, banded=wide and len(values) >= MEDIAN_MIN_RUNS)
            if name == SERIES[0]:  # a thick swatch only where a median is drawn
                handles.append(Line2D([], [], color=colour, linewidth=1.2 if len(values) >= MEDIAN_MIN_RUNS else 0.6,
                                      label=f"{variant} ({len(values)} dated)"))
        if optimum is not None and name in ("validation", "greedy_value"):
            axis.axhline(optimum, color=VARIANT_COLOURS["optimal"], linestyle="--", linewidth=0.8)
        if name == "td_loss":
            axis.set_yscale("log")
        if name == "validation":  # a few evaluations fall far below the rest: fit the axis to the bulk
            shown = np.concatenate([aligned(entry, name, span)[1].ravel() for entry in diagnostics.values()])
            shown = shown[np.isfinite(shown)]
            if len(shown):
                low, high = np.quantile(shown, [0.02, 1.0])
                top = max(high, optimum) if optimum is not None else high
                axis.set_ylim(low - 0.05 * (top - low), top + 0.08 * (top - low))
        axis.axvline(0, color="black", linestyle=":", linewidth=0.8)
        axis.set_xlim(-span * every, span * every)
        axis.set_xticks([-span * every // 2, 0, span * every // 2])  # none at the edges, where labels overhang
        axis.set_ylabel(DIAGNOSTIC_LABELS[name])
        axis.grid(alpha=0.3)
    figure.supxlabel("episodes from the collapse", fontsize=TEXT_PT)  # one label: a column is too narrow
    print_style(*grid)
    if optimum is not None:
        handles.append(Line2D([], [], color=VARIANT_COLOURS["optimal"], linestyle="--", linewidth=0.8,
                              label="optimal controller"))
    figure.legend(handles=handles, fontsize=SMALL_PT, loc="outside upper center", ncols=len(handles) if wide else 2,
                  columnspacing=0.8, handlelength=1.2,
                  title=("collapsed runs (how many): median and interquartile band, or each run where fewer "
                         f"than {MEDIAN_MIN_RUNS}" if wide else "collapsed runs (how many); thick: median"),
                  title_fontsize=SMALL_PT)
    return save_figure(figure, out)


def extension_plot(continued: list[dict], long_runs: dict[str, dict], *, labels: dict[str, str],
                   optimum: float | None = None, out=None) -> Figure:
    """The extension in a column's grid of panels: per continued variant, every continued run's validation curve over
    twice the episodes (collapsed at the first half's end in colour, the runs that had not in grey,
    a dotted line where the study's runs ended); then the long runs' medians and interquartile ranges.

    Args:
        continued: [{title, episodes (V,), curves (S, V), collapsed (S,) bool}].
        long_runs: group → {episodes (V,), median (V,), quartiles (2, V)} (``analysis.extension.long_runs``).
        labels: group → its name in the legend.
    """
    panels = len(continued) + (1 if long_runs else 0)
    rows = math.ceil(panels / 2)
    figure = StudyFigure(figsize=(3.5, 1.1 + 1.5 * rows), layout="constrained")
    grid = np.atleast_1d(figure.subplots(rows, 2, sharey=True, sharex=True, squeeze=False)).ravel()
    for spare in grid[panels:]:
        spare.set_visible(False)
    axes = grid[:panels]
    for axis, panel in zip(axes, continued):
        episodes, curves, collapsed = panel["episodes"], panel["curves"], np.asarray(panel["collapsed"])
        for curve in curves[~collapsed]:
            axis.plot(episodes, curve, color="#999999", linewidth=0.5)
        for curve in curves[collapsed]:
            axis.plot(episodes, curve, color="#c0392b", linewidth=0.6)
        axis.axvline(episodes.max() / 2, color="black", linestyle=":", linewidth=0.8)
        axis.set_title(f"{panel['title']}\n{int(collapsed.sum())} collapsed, {int((~collapsed).sum())} not",
                       fontsize=SMALL_PT)
    if long_runs:
        axis = axes[-1]
        for (name, entry), colour in zip(long_runs.items(), ("#1b6ca8", "#e07b00")):
            episodes = np.asarray(entry["episodes"])
            axis.fill_between(episodes, entry["quartiles"][0], entry["quartiles"][1], color=colour, alpha=0.25,
                              linewidth=0)
            axis.plot(episodes, entry["median"], color=colour, linewidth=1.1,
                      label=f"{labels.get(name, name)} ({len(entry['seeds'])} seeds)")
        axis.axvline(episodes.max() / 2, color="black", linestyle=":", linewidth=0.8)
        axis.set_title("two cells\n(median, quartiles)", fontsize=SMALL_PT)
        figure.legend(*axis.get_legend_handles_labels(), fontsize=SMALL_PT, loc="outside lower center", ncols=2)
    for axis in axes:
        if optimum is not None:
            axis.axhline(optimum, color=VARIANT_COLOURS["optimal"], linestyle="--", linewidth=0.8)
        axis.set_xlabel("training episode")
        axis.grid(alpha=0.3)
    everything = np.concatenate([np.ravel(panel["curves"]) for panel in continued]
                                + [np.ravel(entry["quartiles"]) for entry in long_runs.values()])
    top = max(float(everything.max()), optimum if optimum is not None else -np.inf)
    bottom = float(np.quantile(everything, 0.02))
    axes[0].set_ylim(bottom - 0.05 * (top - bottom), top + 0.08 * (top - bottom))
    for axis in grid[::2]:
        axis.set_ylabel("validation return")
    print_style(*axes)
    return save_figure(figure, out)


REPLICATION_TITLES = {"StandardThirteen": "standard: roughly 13", "NoReplayEleven": "no-replay: roughly 11",
                      "NoTargetTen": "no-target: roughly 10", "NoTargetSimilar": "no-target similar",
                      "NoTargetSimilarMaximum": "no-target: similar maximum",
                      "TargetErraticEarly": "no-target: more erratic early", "ReplayCritical": "replay critical",
                      "TargetNoImpact": "target: no impact"}
"""Each course claim's panel title, in words (the plan names tests by id)."""


REPLICATION_SHOWN = ("t/final/holm", "iqm/final/holm")
"""The protocols the figure draws: the plan's, and the IQM's on the same score under the same Holm
family (the report's table gives every protocol's verdicts)."""
REPLICATION_SHARES = {"pairs_agree": ("two draws agree", "-"), "pairs_both_decided": ("both decided", ":")}


def replication_plot(rows: list[dict], *, protocols=REPLICATION_SHOWN, out=None) -> Figure:
    """How often two disjoint draws of the same study give a claim the same verdict, and how often both
    decide, against the seeds per draw: one panel per course claim, one colour per protocol, each point
    with its 95% Wilson interval over the draws. ``rows``: ``analysis.replication``'s."""
    claims = list(dict.fromkeys(row["claim"] for row in rows))
    columns = 4
    figure = StudyFigure(figsize=(7.0, 1.7 * math.ceil(len(claims) / columns) + 0.5), layout="constrained")
    axes = figure.subplots(math.ceil(len(claims) / columns), columns, sharex=True, sharey=True, squeeze=False)
    colours = dict(zip(protocols, ("#1b6ca8", "#e07b00", "#2a9d4b", "#c0392b")))
    for axis, claim in zip(axes.ravel(), claims):
        for protocol in protocols:
            chosen = [row for row in rows if row["claim"] == claim and row["protocol"] == protocol]
            if not chosen:
                continue
            estimator = protocol.split("/")[0]
            sizes = np.array([row["size"] for row in chosen])
            for key, (label, style) in REPLICATION_SHARES.items():
                share = np.array([row[key]["share"] for row in chosen])
                low, high = np.array([row[key]["ci95"] for row in chosen]).T
                axis.errorbar(sizes, share, yerr=[share - low, high - share], linestyle=style,
                              color=colours[protocol], linewidth=0.9, capsize=1.5,
                              marker="o" if key == "pairs_agree" else "^", markersize=2.5,
                              label=f"{label}: {'mean, t' if estimator == 't' else 'IQM, bootstrap'}")
        axis.set_title(REPLICATION_TITLES.get(claim, claim), fontsize=TEXT_PT)
        axis.set_ylim(0, 1.02)
        axis.grid(alpha=0.3, linewidth=0.5)
        print_style(axis)
    for axis in axes.ravel()[len(claims):]:
        axis.set_visible(False)
    for axis in axes[-1]:
        axis.set_xlabel("seeds per draw")
    for axis in axes[:, 0]:
        axis.set_ylabel("share of pairs")
    handles, labels = axes.ravel()[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=SMALL_PT, frameon=False)
    return save_figure(figure, out)
