# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: pendulum-dqn
#     language: python
#     name: pendulum-dqn
# ---

# %% [markdown]
# # 1 · The discrete-action pendulum
#
# A rigid pendulum of mass $m = 1$ kg and length $l = 1$ m, with viscous friction
# $b = 0.1$, driven by a torque $u$ at its pivot. The angle $\theta$ is measured from the
# **upright** position and wrapped to $[-\pi, \pi)$, so $\theta = \pm\pi$ is hanging straight
# down: a pendulum swinging through the bottom crosses from $+\pi$ to $-\pi$. The trajectory plots
# draw it without that jump: a swing through the bottom carries on past $\pi$, so on their angle
# axis every odd multiple of $\pi$ is hanging down and every even one (0, $\pm 2\pi$) upright. It
# moves by
#
# $$\ddot\theta = \frac{u - b\,\dot\theta + m g l \sin\theta}{m l^2}, \qquad g = 9.8.$$
#
# The agent picks one of 31 torques $u = -5 + 10a/30$ N·m every $\Delta t = 0.1$ s and
# holds it for the step. A step earns $+1$ if it ends with $|\theta| < 0.1\pi$, $-100$ if it
# ends with $|\dot\theta| > 15$, and $0$ otherwise. Episodes start at
# $\theta \sim U[-\pi, \pi]$, $\dot\theta \sim U[-5, 5]$ and are truncated after 100 steps;
# the task is discounted with $\gamma = 0.95$ as if it went on forever.
#
# **The notebooks, in order.** Each reads only what the ones before it made.
#
# 1. *The environment* (this one): the pendulum, its rewards and its simulator.
# 2. *The agent*: DQN's loop, its replay buffer, target network and TD target, worked by hand.
# 3. *The baselines*: tabular Q-learning, and the optimum every later result is read against.
# 4. *The ablation*, one copy per variant: what removing replay or the target network does.
# 5. *The gap study*: which of six changes to DQN move its score, in one factorial design.
# 6. *Phase 2*: the course's claims and the gap study's pick, tested on fresh seeds by a plan
#    written before those seeds were trained.
# 7. *The report*: the findings together, phase 1's own exploratory tests beside phase 2's.
# 8. *A sweep*: how the score depends on a hyperparameter. It is not part of the study's build,
#    since it trains a grid of its own: `nox -s sweep -- --set learning_rate=3e-5,1e-4` runs it.
#
# 01 to 04 are about the pendulum and DQN. 05 to 07 are as much about how a study decides what its
# runs show; each opens with the sections a reader who is here for DQN needs.
#
# **How the code reads.** Each cell computes the numbers it is about in view. The figures, the
# tables and the sentence under each result come from functions of the package, and each sentence
# is built only from the numbers the cell hands it, so it changes when they do. In JupyterLab,
# `name??` shows the source of any of these functions.

# %% tags=["parameters"]
n_check_states = 200
figures_dir = "../build/figures"

# %%

import gymnasium as gym
import numpy as np
from IPython.display import Image, Markdown, display

import pendulum_dqn
from pendulum_dqn.agent.config import DQNConfig
from pendulum_dqn.analysis import figures, narration, numbers
from pendulum_dqn.analysis.evaluation import constant_policy, random_policy, rollouts
from pendulum_dqn.env.dynamics import PendulumConfig
from pendulum_dqn.env.solve_ivp_env import integrator_errors
from pendulum_dqn.pipeline.notebooks import output_folder

figures_dir = output_folder(figures_dir)

# %% [markdown]
# ## The integrator
#
# The course's code integrates each step with `solve_ivp` (RK45, default tolerances).
# The batched simulator uses classic RK4 with 6 fixed substeps in float64 instead. Against
# a tight-tolerance solution (DOP853, $10^{-12}$), over random states with $|\dot\theta| \le 15$
# and random actions, the largest one-step errors are below. The study asks for $10^{-5}$ rad:
# far below the upright zone's half-width of $0.1\pi \approx 0.31$ rad and the speed limit of 15, so
# a step's reward could differ between the integrators only for a state within that distance of
# the zone's edge or of the limit.

# %%
errors = integrator_errors(n_check_states)
display(Markdown(narration.integrator_sentence(errors)))

# %% [markdown]
# ## The Gymnasium environment
#
# `import pendulum_dqn` registers the environment; a reset can start from a given state. The
# observation bounds θ̇ by (max torque + m g l)/b = (5 + 9.8)/0.1 = 148 rad/s, the speed no
# trajectory can exceed (friction then outweighs every torque); the −100 penalty starts far
# below it, at 15.

# %%
env = gym.make(pendulum_dqn.ENV_ID)
observation, _ = env.reset(seed=0, options={"state": (0.05, 0.0)})
observation, reward, terminated, truncated, info = env.step(15)
low, high = env.observation_space.low, env.observation_space.high  # (2,) each: θ, θ̇
bounds = [f"[{numbers.significant(low[i])}, {numbers.significant(high[i])}]" for i in (0, 1)]
theta, speed = (numbers.significant(value) for value in observation)
display(Markdown(f"Observations: θ in {bounds[0]} rad, θ̇ in {bounds[1]} rad/s; {env.action_space.n}"
                 f" actions. One step of action 15 (zero torque) from θ = 0.05: θ = {theta}, "
                 f"θ̇ = {speed}, reward {numbers.plain(reward, 0)}, terminated {terminated}, "
                 f"truncated {truncated}."))

# %% [markdown]
# ## Two trajectories
#
# With zero torque from just off upright, the pendulum falls and swings; friction slowly
# takes its energy. With uniformly random torques its path depends on the draws: the second plot
# is one such run, and nothing in it is steered. On the angle axis each turn over the top adds or
# takes off 2π: an angle near 4π, say, has gone round twice more one way than the other, and every
# even multiple of π is upright again.

# %%
falling = rollouts(constant_policy(15), np.array([[0.05, 0.0]]))
figures.trajectory_plot(falling, title="zero torque from θ = 0.05 rad",
                        out=figures_dir / "env-zero-torque")

# %%
display(Markdown(narration.motion_sentence(falling, "Zero torque")))

# %%
wandering = rollouts(random_policy(seed=0), np.array([[0.05, 0.0]]))
figures.trajectory_plot(wandering, title="uniformly random torques", out=figures_dir / "env-random")

# %%
display(Markdown(narration.motion_sentence(wandering, "Random torques")))

# %%
display(Image(filename=figures.pendulum_animation(falling, figures_dir / "env-zero-torque.gif",
                                                  title="zero torque")))

# %% [markdown]
# ## Exercises
#
# Work each out from the equation of motion first; the collapsed cell below checks the answers
# against the simulator (click its bar to open it).
#
# 1. **Why it must swing.** Held at rest at an angle θ from upright, gravity pulls with a torque
#    m g l sin θ. Up to which angle can the largest torque, 5 N·m, hold the pendulum still? Can the
#    full torque, held constant, lift it from hanging at rest to upright? (Compare the work the
#    torque does over half a turn with the energy the bob needs to rise by 2l.)
# 2. **The free fall.** Falling from upright at rest with zero torque, how fast is the pendulum at
#    the bottom, by conservation of energy and without friction? Does a free fall ever earn the
#    −100 penalty?
# 3. **The best return.** A policy that keeps the pendulum upright from the first step to the last
#    earns +1 a step. What is its discounted return over the 100 steps with γ = 0.95, and what would
#    it be if the episode went on forever?
# 4. **Write a step yourself.** In two lines of NumPy, advance the pendulum by one control period
#    with explicit Euler (θ ← θ + dt·θ̇ and θ̇ ← θ̇ + dt·θ̈, with θ̈ from the equation of motion) from
#    θ = π/2, θ̇ = 0 at full torque. How far does your state land from `rk4_step`'s (in
#    `pendulum_dqn/env/dynamics.py`), and is that small beside RK4's own error above?

# %% tags=["answers"] jupyter={"source_hidden": true, "outputs_hidden": true}
from pendulum_dqn.analysis import exercises
from pendulum_dqn.env.dynamics import angular_acceleration, rk4_step

pendulum, gamma = PendulumConfig(), DQNConfig().gamma
# u = m g l sin θ
held_angle = np.arcsin(pendulum.max_torque / (pendulum.mass * pendulum.gravity * pendulum.length))
# +5 N·m from hanging
full_torque = rollouts(constant_policy(pendulum.n_actions - 1), np.array([[np.pi, 0.0]]))
closest = np.abs(full_torque.states[0, :, 0]).min()  # the nearest it comes to upright, rad
half_turn_work = pendulum.max_torque * np.pi  # J: the full torque held over half a turn
bottom_speed = np.sqrt(4 * pendulum.gravity / pendulum.length)  # ½ m l² ω² = 2 m g l
horizon_return = (1 - gamma ** pendulum.horizon) / (1 - gamma)  # Σ_{t<H} γ^t
theta, speed, torque = np.pi / 2, 0.0, pendulum.max_torque  # exercise 4's start
euler = (theta + pendulum.dt * speed,
         speed + pendulum.dt * angular_acceleration(theta, speed, torque, pendulum))
rk4 = rk4_step(theta, speed, torque, pendulum)
display(Markdown(exercises.numbered([
    exercises.holding_answer(pendulum, held_angle, half_turn_work, closest),
    exercises.free_fall_answer(pendulum, bottom_speed, np.abs(falling.states[0, :, 1]).max()),
    exercises.best_return_answer(pendulum.horizon, gamma, horizon_return),
    exercises.euler_answer(euler, rk4, errors["rk4_max_error"], pendulum.horizon)])))

# %% [markdown]
# ## What to take away
#
# - The state is (θ, θ̇), with θ = 0 upright and θ = ±π hanging down; the angle wraps there.
# - The torque limit is too weak to lift the pendulum straight up (exercise 1): a policy that
#   balances must first swing it back and forth to pump energy in, reversing its push at least once.
# - A step earns +1 near upright and −100 beyond the speed bound, so with γ = 0.95 no discounted
#   return can exceed 1/(1 − γ) = 20: a learned value above it is an overestimate.

# %% [markdown]
# ## Where this notebook's sentences are made
#
# Each generated sentence above comes from a short function of the package, given the numbers its
# cell computed. The collapsed cell below lists each one with its file and line (click its bar to
# open it): open the file there to read every `if` that chooses a word (02 prints one in full).

# %% tags=["rules"] jupyter={"source_hidden": true, "outputs_hidden": true}
display(Markdown(narration.sentence_index(
    narration.integrator_sentence, narration.motion_sentence)))
