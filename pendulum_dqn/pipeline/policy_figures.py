"""The figures of one policy view (analysis.views): its policy, value and visitation maps, its swing-up."""

from __future__ import annotations

from pathlib import Path

from ..analysis import figures
from ..analysis.evaluation import StateGrid
from ..analysis.views import PolicyView

GRID_RESOLUTION = 101


def policy_figures(view: PolicyView, stem: str | Path, *, grid_resolution: int = GRID_RESOLUTION,
                  visitation_episodes: int = 1000) -> dict:
    """Policy, value and visitation maps, the swing-up trajectory and its GIF, as stem-*.{pdf,png,gif};
    with the visitation density (n_thetadot, n_theta) the map draws, for the notebook's sentence."""
    grid = StateGrid.regular(grid_resolution)
    rollout = view.example_rollout()
    density = view.visitation(grid, episodes=visitation_episodes)
    stem = Path(stem)
    return {
        "policy": figures.policy_heatmap(view.torque_map(grid), grid, title=f"{view.name}: greedy torque",
                                         out=f"{stem}-policy"),
        "value": figures.value_heatmap(view.value_map(grid), grid, title=f"{view.name}: V(s)",
                                       out=f"{stem}-value"),
        "density": density,
        "visitation": figures.visitation_heatmap(
            density, grid,
            title=f"{view.name}:\nstates visited in {visitation_episodes} greedy episodes",
            out=f"{stem}-visitation"),
        "trajectory": figures.trajectory_plot(rollout, title=f"{view.name}: from hanging down at rest",
                                              out=f"{stem}-trajectory"),
        "animation": figures.pendulum_animation(rollout, f"{stem}-swing.gif", title=view.name),
    }
