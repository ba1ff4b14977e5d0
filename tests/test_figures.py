"""Each figure from a tiny saved study: a non-empty file, the same bytes twice."""

import numpy as np
import pytest

from pendulum_dqn.analysis import figures, views
from pendulum_dqn.analysis.evaluation import Rollouts, StateGrid
from pendulum_dqn.analysis.tables import ablation_summaries, ablation_table_markdown
from pendulum_dqn.pipeline.cli import main
from pendulum_dqn.pipeline.latex_tables import ablation_table_latex
from pendulum_dqn.storage.study import Study


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("study")
    assert main(["train", "--variants", "all", "--seeds", "2", "--episodes", "3", "--eval-every-episodes", "1",
                 "--n-eval-states", "5", "--out", str(folder), "--quiet", "--workers", "1"]) == 0
    return Study.load(folder)


GRID = StateGrid.regular(21)


def every_figure(study, out):
    agent = views.run_view(views.representative_run(study, "standard"))
    rollout = agent.example_rollout()
    figures.learning_curves(study, "standard", optimum={"discounted": 12.0, "undiscounted": 40.0}, out=out / "curves")
    expected = study.stacked("standard", "eval_greedy_value").mean(-1)
    earned = study.eval_curve("standard", discounted=True)
    figures.value_estimates_plot(study.eval_episodes("standard"), expected, earned, variant="standard", bound=20.0,
                                 optimum=12.0, out=out / "value-estimates")
    figures.policy_heatmap(agent.torque_map(GRID), GRID, title="policy", out=out / "policy")
    figures.value_heatmap(agent.value_map(GRID), GRID, title="value", out=out / "value")
    values, torques = agent.value_map(GRID), agent.torque_map(GRID)
    figures.value_heatmap({"one": values, "beside": values - 30}, GRID, out=out / "values")
    figures.policy_heatmap({"one": torques, "beside": -torques}, GRID, out=out / "policies")
    figures.visitation_heatmap(agent.visitation(GRID, episodes=20), GRID, title="visits", out=out / "visits")
    figures.trajectory_plot(rollout, title="trajectory", out=out / "trajectory")
    figures.pendulum_animation(rollout, out / "swing.gif", title="swing")
    figures.pendulum_animation({f"panel {i}": rollout for i in range(4)}, out / "four.gif")
    figures.ablation_plot(study, out=out / "ablation")
    figures.share_of_optimum_plot(shares(study), target=0.95, out=out / "share")
    collapse_figure(study, out=out / "collapse")
    diagnostics_figure(study, out=out / "diagnostics")
    extension_figure(study, out=out / "extension")
    figures.effects_plot(EFFECTS, titles=EFFECT_TITLES, out=out / "effects")
    (out / "table.tex").write_text(ablation_table_latex(ablation_summaries(study)))


EFFECT_TITLES = {"final": "final test score", "best": "checkpoint test score", "collapse": "collapse rate"}
EFFECTS = [{"label": label, "score": score, "estimate": estimate, "ci95": [estimate - 0.4, estimate + 0.3],
            "verdict": verdict}
           for score in EFFECT_TITLES
           for label, estimate, verdict in (("Huber loss", 0.6, "helps"), ("double Q", -0.1, "inconclusive"),
                                            ("Adam", -0.9, "hurts"), ("clip at 10", 0.0, "inconclusive"),
                                            ("lr 3e-4", 0.5, "helps"), ("buffer 100k", 0.2, "inconclusive"))]
"""Synthetic main effects of the gap study, one of each verdict per response."""


def collapse_figure(study, out=None):
    """Seed 0 kept, the others marked collapsed (the first with a collapse episode): both styles drawn."""
    episodes = study.eval_episodes("standard")
    collapsed = np.arange(len(study.runs["standard"])) > 0
    when = [int(episodes[1])] + [None] * (int(collapsed.sum()) - 1)
    panel = {"title": "standard", "episodes": episodes, "curves": study.eval_curve("standard", discounted=True),
             "collapsed": collapsed, "collapse_episodes": when}
    return figures.collapse_plot([panel, {**panel, "title": "the same again"}], optimum=12.0, out=out)


def diagnostics_figure(study, out=None, wide=False):
    """Every run of every variant marked collapsed at the second evaluation: thin lines and medians drawn."""
    from pendulum_dqn.analysis.diagnostics import group_diagnostics

    entries = {}
    for variant in study.groups:
        entry = group_diagnostics(study, variant, horizon=100)
        for run in entry["runs"]:
            run.update(collapsed=True, collapse_episode=entry["episodes"][1])
        entries[variant] = {**entry, "runs": entry["runs"] * 2}  # 4 runs: a median too
    return figures.diagnostics_plot(entries, every=1, optimum=12.0, span=2, wide=wide, out=out)


def extension_figure(study, out=None):
    """The extension's figure with the fixture's runs standing in for continued and long runs."""
    episodes, curves = study.eval_episodes("standard"), study.eval_curve("standard", discounted=True)
    low, median, high = np.quantile(curves, [0.25, 0.5, 0.75], axis=0)
    panel = {"title": "no-replay-no-target", "episodes": episodes, "curves": curves,
             "collapsed": np.arange(len(curves)) > 0}
    long_runs = {name: {"episodes": episodes.tolist(), "median": median.tolist(), "quartiles": [low.tolist(),
                                                                                                high.tolist()],
                        "seeds": study.seeds("standard")} for name in ("long-course", "long-confirmed")}
    return figures.extension_plot([panel, panel, panel], long_runs,
                                  labels={"long-course": "the course's cell", "long-confirmed": "the confirmed cell"},
                                  optimum=12.0, out=out)


def sweep_figure():
    """A sensitivity plot of a synthetic two-field sweep (analysis.sensitivity's cells)."""
    from pendulum_dqn.analysis.sensitivity import Cell

    cells = [Cell(variant, (("learning_rate", lr), ("target_period", period)), (0, 1, 2),
                  np.array([11.0, 11.5, 12.0]) - (lr == 1e-3))
             for variant in ("standard", "no-target") for lr in (1e-4, 3e-4, 1e-3) for period in (10, 100)]
    return figures.sensitivity_plot(["learning_rate", "target_period"], cells, "learning_rate")


def shares(study):
    return {variant: study.scores(variant, "final") / 12.0 for variant in study.groups}


def test_every_figure_written_and_byte_identical(study, tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    every_figure(study, first)
    every_figure(study, second)
    names = sorted(p.name for p in first.iterdir())
    assert names == sorted(["curves.pdf", "curves.png", "policy.pdf", "policy.png", "value.pdf", "value.png",
                            "visits.pdf", "visits.png", "trajectory.pdf", "trajectory.png", "swing.gif",
                            "ablation.pdf", "ablation.png", "share.pdf", "share.png", "collapse.pdf",
                            "collapse.png", "diagnostics.pdf", "diagnostics.png", "extension.pdf", "extension.png",
                            "effects.pdf", "effects.png", "table.tex", "four.gif", "values.pdf", "values.png",
                            "policies.pdf", "policies.png", "value-estimates.pdf", "value-estimates.png"])
    for name in names:
        data = (first / name).read_bytes()
        assert len(data) > 500, name
        assert data == (second / name).read_bytes(), f"{name} differs between two runs"
    assert not list(first.glob(".*")), "a temporary file was left behind"


def test_a_study_loads_only_the_groups_asked_for(study):
    only = Study.load(study.folder, groups=("no-target",))
    assert only.groups == ["no-target"] and only.seeds("no-target") == study.seeds("no-target")


def test_study_loads_with_seed_axis(study):
    assert study.groups == ["standard", "no-target", "no-replay", "no-replay-no-target"]
    assert study.eval_curve("standard", discounted=True).shape == (2, 3)
    assert study.scores("no-replay", "best", discounted=False).shape == (2,)
    assert study.scores("standard", "tail").shape == study.evaluation_se("standard", "final").shape == (2,)
    with pytest.raises(ValueError, match="unknown score"):
        study.scores("standard", "max")


def test_maps_have_grid_shape_and_units(study):
    agent = views.run_view(views.representative_run(study, "no-target"))
    torques = agent.torque_map(StateGrid.regular((9, 7)))
    assert torques.shape == (7, 9) and np.all(np.abs(torques) <= 5.0)
    values = agent.value_map(StateGrid.regular((9, 7)))
    assert values.shape == (7, 9) and np.all(np.isfinite(values))
    density = agent.visitation(GRID, episodes=10)
    assert density.shape == GRID.shape and density.sum() == pytest.approx(1.0)


def test_representative_run_is_the_median_seed(study):
    scores = study.scores("standard", "final")
    chosen = views.representative_run(study, "standard")
    assert scores[study.seeds("standard").index(chosen.spec.seed)] == np.sort(scores)[0]  # lower middle of two


def test_ablation_table_has_a_column_per_variant(study):
    summaries = ablation_summaries(study)
    markdown = ablation_table_markdown(summaries)
    assert markdown.splitlines()[0] == "| score | standard | no-target | no-replay | no-replay-no-target |"
    assert "final weights, test states, discounted" in markdown and "±" in markdown
    latex = ablation_table_latex(summaries)
    assert latex.count(r"\pm") == 4 * 4 and r"\begin{tabular}{lcccc}" in latex


def test_a_column_of_one_run_shows_its_value_without_a_spread_or_interval():
    from pendulum_dqn.analysis.statistics import summarize
    from pendulum_dqn.analysis.tables import ROWS

    one = {label: summarize([12.6]) for _, _, label in ROWS}
    row = ablation_table_markdown({"optimal": one}).splitlines()[2]
    assert row == "| final weights, test states, discounted | 12.60 (one run: no spread, no interval) |"
    errors = {"optimal": {label: 0.1 for _, _, label in ROWS}}
    row = ablation_table_markdown({"optimal": one}, standard_errors=errors).splitlines()[2]
    assert row == "| final weights, test states, discounted | 12.60 (s.e. 0.10 over its start states) |"


COLUMN_IN, TEXT_IN = 252 / 72.27, 516 / 72.27
"""IEEEtran conference: \\columnwidth = 252 pt and \\textwidth = 516 pt (TeX points)."""


def printed_widths() -> dict[str, float]:
    """Each figure the report includes (by the suffix that names its kind) → its printed width in inches."""
    import re
    from pathlib import Path

    tex = (Path(__file__).resolve().parent.parent / "report" / "main.tex").read_text()
    widths = {}
    pattern = r"\\includegraphics\[width=([\d.]*)\\(textwidth|columnwidth)\]\{([\w-]+)\.pdf\}"
    for fraction, unit, name in re.findall(pattern, tex):
        widths[name] = float(fraction or 1) * (TEXT_IN if unit == "textwidth" else COLUMN_IN)
    for name in re.findall(r"\\fig\{([\w-]+)\.pdf\}", tex):  # \fig{} is \figurefile{\columnwidth}
        widths[name] = COLUMN_IN
    for unit, name in re.findall(r"\\figurefile\{\\(textwidth|columnwidth)\}\{([\w-]+)\.pdf\}", tex):
        widths[name] = TEXT_IN if unit == "textwidth" else COLUMN_IN
    return widths


def smallest_printed_text(figure, printed_width_in: float) -> float:
    """The smallest font of any visible text in ``figure``, in points as printed at that width."""
    from matplotlib.text import Text

    figure.canvas.draw()  # lays out the ticks, so their labels exist
    sizes = [text.get_fontsize() for text in figure.findobj(Text) if text.get_visible() and text.get_text().strip()]
    return min(sizes) * printed_width_in / figure.get_figwidth()


def report_figures(study) -> dict:
    """Every kind of figure the report or a notebook draws, from the tiny study."""
    agent = views.run_view(views.representative_run(study, "standard"))
    return {"curves": figures.learning_curves(study, "standard", optimum={"discounted": 12.0, "undiscounted": 90.0},
                                              seed=views.representative_run(study, "standard").spec.seed),
            "policy": figures.policy_heatmap(agent.torque_map(GRID), GRID, title="standard: greedy torque"),
            "value": figures.value_heatmap(agent.value_map(GRID), GRID, title="standard: V(s)"),
            "visitation": figures.visitation_heatmap(agent.visitation(GRID, episodes=20), GRID,
                                                     title="no-replay-no-target: states visited in 1000 greedy "
                                                           "episodes"),
            "trajectory": figures.trajectory_plot(agent.example_rollout(),
                                                  title="no-replay-no-target: from hanging down at rest"),
            "ablation": figures.ablation_plot(study, optimum={"discounted": 12.0, "undiscounted": 90.0}),
            "profile": figures.performance_profile_plot({v: study.scores(v, "final") for v in study.groups},
                                                        optimum=12.0),
            "collapse": collapse_figure(study),
            "diagnostics": diagnostics_figure(study),
            "diagnostics, notebook": diagnostics_figure(study, wide=True),
            "extension": extension_figure(study),
            "effects": figures.effects_plot(EFFECTS, titles=EFFECT_TITLES),
            "epsilon": figures.epsilon_schedule_plot(study.runs["standard"][0].spec.config),
            "batches": figures.batch_states_plot({"replay: one batch": (np.zeros((4, 2)), np.arange(4)),
                                                  "no replay: one batch": (np.ones((4, 2)), np.zeros(4, int))}),
            "sensitivity": sweep_figure(),
            "levels": figures.levels_plot({v: study.scores(v, "final") for v in study.groups},
                                          claimed={"standard": 13.0, "no-replay": 11.0}, margin=1.0, optimum=12.7,
                                          target_share=0.95),
            "replication": figures.replication_plot(replication_rows()),
            "replication, notebook": figures.replication_plot(replication_rows(), protocols=("t/final/holm",)),
            "action_values": figures.action_values_plot(
                {"hanging down": np.linspace(0, 21, 31), "upright": np.ones(31)}, np.linspace(-5, 5, 31), bound=20.0,
                title="standard (seed 0)", optimum={"hanging down": np.linspace(0, 19, 31), "upright": np.zeros(31)}),
            "cells": figures.share_of_optimum_plot({f"{i} huber + double + adam + clip + lr + buffer":
                                                    np.array([0.9, 0.95, 0.97]) for i in range(17)},
                                                   target=0.95, row_height=0.17,
                                                   xlabel=figures.CELLS_XLABEL)}  # the gap study's longest label


def replication_rows() -> list[dict]:
    """analysis.replication's rows for every claim and protocol at two sizes (made-up shares)."""
    from pendulum_dqn.analysis.replication import PROTOCOLS

    share = {"share": 0.6, "ci95": [0.5, 0.7]}
    return [{"size": size, "protocol": "/".join(protocol), "claim": claim, "pairs_agree": share,
             "pairs_both_decided": share}
            for claim in figures.REPLICATION_TITLES for protocol in PROTOCOLS for size in (5, 10)]


def test_every_label_of_the_report_prints_at_7_pt_or_more(study):
    """The layout test reads the same from the built PDF (tests/report_layout.py); this one needs no LaTeX."""
    made = report_figures(study)
    widths = printed_widths()
    assert len(widths) >= 4
    for name, width in widths.items():
        kind = "profile" if name == "performance-profile" else name.rsplit("-", 1)[-1]
        assert kind in made, f"the report includes {name}.pdf, which this test does not draw"
        size = smallest_printed_text(made[kind], width)
        assert size >= 7.0 - 1e-9, f"{name}.pdf prints its smallest text at {size:.1f} pt"


def test_no_text_of_any_figure_is_clipped(study):
    """Everything each figure draws (titles, labels, tick labels, legends) lies inside its canvas:
    the tight bounding box of what was drawn, which counts only the ticks in view."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    for name, figure in report_figures(study).items():
        canvas = FigureCanvasAgg(figure)
        canvas.draw()
        drawn = figure.get_tightbbox(canvas.get_renderer())  # inches
        width, height = figure.get_size_inches()
        slack = 1 / figure.dpi
        assert (drawn.x0 >= -slack and drawn.y0 >= -slack and drawn.x1 <= width + slack
                and drawn.y1 <= height + slack), f"{name}: drawn over {drawn}, the canvas is {width} × {height} in"


def test_angle_traces_cross_hanging_down_in_one_stroke():
    """A swing through the bottom (+π to −π) continues past π instead of jumping; a full turn climbs 2π."""
    theta = figures.unwrapped_angle(np.array([3.0, 3.1, -3.1, -3.0]))
    np.testing.assert_allclose(theta, [3.0, 3.1, 2 * np.pi - 3.1, 2 * np.pi - 3.0])
    turning = np.angle(np.exp(1j * np.linspace(0.0, 4 * np.pi, 50)))  # two full turns, wrapped
    np.testing.assert_allclose(figures.unwrapped_angle(turning)[-1], 4 * np.pi, atol=1e-9)


def test_angle_ticks_name_upright_and_down():
    ticks, names = figures.angle_ticks(-np.pi, 2 * np.pi)
    np.testing.assert_allclose(ticks, [-np.pi, 0.0, np.pi, 2 * np.pi])
    assert names == ["−π down", "0 up", "π down", "2π up"]
    many, _ = figures.angle_ticks(0.0, 40 * np.pi)  # a run that spins: at most seven ticks
    assert len(many) <= 7


def test_trajectory_draws_theta_as_one_stroke():
    """The θ panel's line holds no gap and no step of π or more between successive points."""
    states = np.zeros((1, 4, 2))
    states[0, :, 0] = [3.0, 3.1, -3.1, -3.0]
    rollout = Rollouts(states=states, actions=np.zeros((1, 3), dtype=np.int64), rewards=np.zeros((1, 3)))
    figure = figures.trajectory_plot(rollout, title="through the bottom")
    (line,) = figure.axes[0].get_lines()
    drawn = line.get_ydata()
    assert np.isfinite(drawn).all() and np.abs(np.diff(drawn)).max() < np.pi


def test_no_legend_overlaps_a_title_or_an_axes(study):
    """In every figure no legend's box meets a title's, and a figure's legend meets no axes (the
    trajectory's legend once sat on its title)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    for name, figure in report_figures(study).items():
        canvas = FigureCanvasAgg(figure)
        canvas.draw()
        renderer = canvas.get_renderer()
        titles = [axis.title.get_window_extent(renderer) for axis in figure.axes if axis.get_title()]
        panels = [axis.get_window_extent(renderer) for axis in figure.axes if axis.get_visible()]
        for legend in [*figure.legends, *(axis.get_legend() for axis in figure.axes if axis.get_legend())]:
            box = legend.get_window_extent(renderer)
            assert not any(box.overlaps(title) for title in titles), f"{name}: a legend overlaps a title"
            if legend in figure.legends:
                assert not any(box.overlaps(panel) for panel in panels), f"{name}: a legend overlaps an axes"


def test_the_action_values_sentence_reads_the_greedy_action_against_the_optimum():
    from pendulum_dqn.analysis import narration

    torques = np.linspace(-5, 5, 3)
    text = narration.action_values_sentence({"upright at rest": np.array([1.0, 3.0, 2.0])},
                                            {"upright at rest": np.array([0.5, 2.5, 2.75])}, torques, "standard")
    assert text == ("- **upright at rest**: standard takes 0.00 N·m and values it at 3.00, 0.25 above V* = 2.75. "
                    "Under Q* that torque is worth 0.25 less than the best, 5.00 N·m. Its values spread over 2.0 "
                    "across the actions, Q*'s over 2.2.")  # no reading: the learned spread is not twice Q*'s


def test_the_action_values_sentence_reads_flat_and_noisy_states_once_each():
    from pendulum_dqn.analysis import narration

    torques = np.linspace(-5, 5, 3)
    learned = {"hanging down": np.array([3.0, 1.0, 0.0]), "upright": np.array([20.1, 20.3, 20.0]),
               "spinning": np.array([9.0, 9.5, 10.0])}
    optimal = {"hanging down": np.array([2.4, 2.5, 2.6]), "upright": np.full(3, 20.0),
               "spinning": np.array([10.01, 10.0, 10.0])}  # Q* flat
    text = narration.action_values_sentence(learned, optimal, torques, "standard")
    # the cost of each choice under Q*, by hand: V* − Q*(s, the learned argmax)
    costs = {state: optimal[state].max() - optimal[state][np.argmax(q)] for state, q in learned.items()}
    assert costs["hanging down"] == pytest.approx(0.2)  # −5 N·m learned, +5 N·m best
    assert "Under Q* that torque is worth 0.20 less than the best, 5.00 N·m." in text
    assert "Under Q* that torque is worth 0.01 less than the best, −5.00 N·m." in text  # spinning: flat Q*
    assert "Under Q* that torque is worth as much as the best." in text  # upright: Q* tied, no cost
    assert "Q*'s by under 0.001." in text  # the upright state's flat Q*
    assert text.endswith("At **upright** and **spinning** Q* spreads by under 0.05. For the optimum every torque "
                         "there is about as good, so the network's choice costs little at that step. How far its "
                         "values lie from V* there is an error of their level, not of the choice. "
                         "At **hanging down** the learned values spread over more "
                         "than 2 times as far as Q*'s, so their differences between actions are mostly error, and "
                         "which action comes out on top says little.")


def test_the_animation_plays_four_panels_in_step(tmp_path):
    """Four rollouts in a 2 × 2 GIF of one frame per state; the readout sits below the pendulum."""
    from PIL import Image

    from pendulum_dqn.analysis.evaluation import rollouts

    episode = rollouts(lambda states: np.zeros(len(states), dtype=np.int64), np.array([[-np.pi, 0.0]]))
    path = figures.pendulum_animation({f"panel {i}": episode for i in range(4)}, tmp_path / "four.gif")
    with Image.open(path) as movie:
        assert movie.n_frames == episode.states.shape[1] and movie.size == (round(6.0 * figures.ANIMATION_DPI),
                                                                             round(6.8 * figures.ANIMATION_DPI))


def test_blitted_frames_are_full_draws_of_each_frame():
    """The animation draws its background once and its moving artists per frame: each frame's pixels
    equal a full draw of the figure at that frame."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(2.0, 2.0), dpi=50)
    FigureCanvasAgg(figure)
    axis = figure.subplots()
    axis.set_xlim(-1, 1)
    axis.set_ylim(-1, 1)
    axis.fill_between([-1, 1], -0.2, 0.2, color="#2a9d4b", alpha=0.2)
    (line,) = axis.plot([], [], linewidth=3)
    label = axis.text(0.0, -0.8, "", ha="center")
    axis.axis("off")  # as in the animation: no spine or tick to draw above the moving line

    def draw(frame):
        line.set_data([0.0, np.sin(frame)], [0.0, np.cos(frame)])
        label.set_text(f"frame {frame}")
        return [line, label]

    blitted = figures._blitted_frames(figure, draw, 4)
    for artist in (line, label):
        artist.set_animated(False)
    for frame, image in enumerate(blitted):
        draw(frame)
        buffer = io.BytesIO()
        figure.savefig(buffer, format="rgba", dpi=figure.dpi)
        full = np.frombuffer(buffer.getbuffer(), np.uint8).reshape(image.size[1], image.size[0], 4)[..., :3]
        assert np.array_equal(np.asarray(image), full)


def study_config():
    from pendulum_dqn.agent.config import DQNConfig

    return DQNConfig()


def test_inline_figures_show_their_smallest_text_at_10_points_or_more():
    """A notebook shows a figure's PNG pixel for pixel: at SCREEN_DPI the paper's 7-pt text is ≥ 10 pt
    on a 96-dpi screen, and the paper's files keep their column size."""
    import io

    from PIL import Image

    assert min(figures.TEXT_PT, figures.SMALL_PT) * figures.SCREEN_DPI / figures.SCREEN_POINTS_PER_INCH >= 10
    figure = figures.epsilon_schedule_plot(study_config())
    with Image.open(io.BytesIO(figure._repr_png_())) as shown:
        assert shown.size[0] == round(figure.get_figwidth() * figures.SCREEN_DPI)
    assert figure.get_figwidth() <= 7.0  # the paper's column or page width, not enlarged for the screen



def test_a_fitted_axis_keeps_the_reference_line_in_view():
    """The learning curves fit their y-axis to the learned phase; the optimum's dashed line, which every
    table reads a score against, must not fall outside it (it did in the discounted panels)."""
    from matplotlib.figure import Figure

    axis = Figure().subplots()
    episodes = np.arange(1, 201)
    curves = np.tile(np.linspace(0.0, 5.0, 200), (4, 1))  # (S, T), far below the optimum
    figures.fit_learned_phase(axis, episodes, curves)
    assert axis.get_ylim()[1] < 12.0
    figures.fit_learned_phase(axis, episodes, curves, keep=(12.0,))
    low, high = axis.get_ylim()
    assert low < 0.5 and high > 12.0


def test_the_batch_plot_draws_every_state_of_each_batch_and_counts_its_episodes():
    states = np.array([[0.1, 1.0], [0.2, 2.0], [-3.0, -4.0]])
    figure = figures.batch_states_plot({"replay": (states, np.array([0, 5, 9])),
                                        "no replay": (states[:2], np.array([7, 7]))})
    replay, no_replay = figure.axes[:2]
    np.testing.assert_array_equal(replay.collections[0].get_offsets(), states)
    assert replay.get_title() == "replay\n3 episodes in 3 draws"
    assert no_replay.get_title() == "no replay\n1 episode in 2 draws"


def test_learning_curves_draw_the_median_the_middle_half_and_one_seed_alone(study):
    """From three seeds the greedy panels draw the seeds' median (thick), their middle half (a band) and the
    chosen seed's own curve (thin), which the legend names; one seed's dip moves the median little."""
    import dataclasses

    runs = study.runs["standard"]
    third = dataclasses.replace(runs[0], spec=dataclasses.replace(runs[0].spec, seed=7),
                                eval_discounted_return=runs[0].eval_discounted_return - 50.0)  # a deep dip
    three = dataclasses.replace(study, runs={"standard": [*runs, third]})
    figure = figures.learning_curves(three, "standard", seed=7)
    greedy = three.eval_curve("standard", discounted=True)  # (3, V)
    drawn = [line.get_ydata() for line in figure.axes[2].get_lines()]
    assert any(np.allclose(y, np.median(greedy, 0)) for y in drawn)
    assert any(np.allclose(y, greedy[2]) for y in drawn)  # seed 7 alone
    assert "seed 7 alone (greedy panels)" in [text.get_text() for text in figure.legends[0].get_texts()]
