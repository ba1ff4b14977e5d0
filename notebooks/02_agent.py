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
# # 2 · The agent
#
# DQN (Mnih et al., 2015) as the study specifies it: a 2 → 64 → 64 → 31 tanh network,
# uniform experience replay from a ring buffer, a hard-copied target network, an
# ε-greedy behaviour policy, AdamW on the mean-squared TD error, one gradient step per
# environment step once the buffer holds a minibatch.

# %% tags=["parameters"]
episodes = 30  # the short run's
seeds = 2
try_episodes = 300  # the try-it cell's runs
figures_dir = "../build/figures"

# %%
import numpy as np
import torch
from IPython.display import Markdown, display

from pendulum_dqn.agent.config import DQNConfig, variant_config
from pendulum_dqn.analysis import figures, narration, numbers
from pendulum_dqn.pipeline import notebook_tables
from pendulum_dqn.pipeline.notebooks import output_folder

figures_dir = output_folder(figures_dir)
config = DQNConfig()
shown = ("hidden_size", "gamma", "learning_rate", "optimizer", "loss", "batch_size",
         "replay_capacity", "target_period", "epsilon_start", "epsilon_end",
         "epsilon_anneal_steps", "episodes")
display(Markdown(notebook_tables.config_table(config, shown)))

# %% [markdown]
# ## The algorithm in one file
#
# `pendulum_dqn/agent/reference.py` is DQN for one run, written as the course's Algorithm 1
# reads: the comments are the pseudocode's lines. It is the reference every fast engine is held
# to (`tests/test_trainer.py`): the batched trainer below gives the same returns on the same
# seed. Its episode loop:

# %%
import inspect

from pendulum_dqn.agent.reference import reference_dqn

source = inspect.getsource(reference_dqn)
loop = source[source.index("    for _ in range(config.episodes):"):]  # from the episodes' loop
display(Markdown("```python\n" + loop + "```"))

# %% [markdown]
# Run for a few episodes, it agrees with the batched trainer on the same seed, return for return
# (the trainer's compiled kernel and this loop draw the same random numbers in the same order):

# %%
from pendulum_dqn.training.protocol import RunSpec
from pendulum_dqn.training.trainer import train

check = DQNConfig(episodes=3, eval_every_episodes=3)
reference_run = reference_dqn(0, check)
batched_run = train([RunSpec("standard", 0, check)])[0]
np.testing.assert_array_equal(reference_run["train_return"], batched_run.train_return)
# (3,) one return an episode
returns = ", ".join(numbers.plain(float(r), 0) for r in reference_run["train_return"])
display(Markdown(f"The three episodes' training returns, equal in both: {returns}."))

# %% [markdown]
# ## The network
#
# Weights are drawn as `nn.Linear` draws them, from the run's own generator. Every run
# of a batch holds its weights in one stacked tensor with a leading run axis.

# %%
from pendulum_dqn.agent.network import initial_parameters, q_values

parameters = initial_parameters(np.random.default_rng(0), hidden_size=config.hidden_size,
                                n_actions=31)
{name: value.shape for name, value in parameters.items()}

# %% [markdown]
# ## The replay buffer
#
# A ring: with capacity 4, the fifth and sixth transitions overwrite the first two.
# "No replay" is this buffer with capacity equal to the batch size: each update draws its batch
# uniformly, with replacement, from only the latest transitions, so consecutive, strongly
# correlated steps fill it, and some of them twice (the count is computed below). "No target" is
# the other ablation: the target network is copied after every step (`target_period = 1`), so the
# TD target below is computed by the network being trained.

# %%
from pendulum_dqn.agent.replay import BatchedReplay

buffer = BatchedReplay([4], device=torch.device("cpu"))
for step in range(6):
    buffer.add(torch.tensor([[step, 0.0]]), torch.tensor([step]), torch.tensor([float(step)]),
               torch.tensor([[step + 1.0, 0.0]]))
held = [int(reward) for reward in buffer.transitions(0)[2]]  # each transition's reward is its step
display(Markdown(f"Slots 0 to 3 hold the transitions of steps {', '.join(map(str, held))}: steps 4 "
                 f"and 5 overwrote 0 and 1. It holds {int(buffer.sizes()[0])} transitions."))

# %%
batch_size, capacity = config.batch_size, variant_config("no-replay", config).replay_capacity
distinct = capacity * (1 - (1 - 1 / capacity) ** batch_size)  # expected, drawing with replacement
display(Markdown(f"Without replay a batch of {batch_size} draws from the latest {capacity} "
                 f"transitions and holds about {numbers.plain(distinct, 0)} distinct ones: each is "
                 f"missed with probability (1 − 1/{capacity})^{batch_size}."))

# %% [markdown]
# What that does to a minibatch, drawn. Uniformly random torques from 100 random resets fill a
# buffer of 10,000 transitions, as the study's buffer is filled by its first 100 episodes. A batch
# drawn from all of it (replay) spreads over the state space; one drawn from the latest
# transitions (no replay) lies along the one or two episodes that made them, so its targets and
# its gradient all follow one stretch of one trajectory. Points of one colour come from one episode
# (ten colours, repeated across the episodes).

# %%
from pendulum_dqn.analysis.evaluation import random_policy, rollouts
from pendulum_dqn.env.dynamics import PendulumConfig, sample_initial_states

rng, pendulum = np.random.default_rng(0), PendulumConfig()
filled = rollouts(random_policy(seed=0), sample_initial_states(rng, 100, pendulum))
visited = filled.states[:, 1:].reshape(-1, 2)  # (10000, 2) the states, in the order they came
episode = np.repeat(np.arange(100), pendulum.horizon)  # (10000,) the episode of each
draws = {"replay": rng.integers(0, len(visited), batch_size),  # (128,) indices into the buffer
         "no replay": rng.integers(len(visited) - capacity, len(visited), batch_size)}
figures.batch_states_plot({f"{name}: one batch": (visited[index], episode[index])
                           for name, index in draws.items()})

# %% [markdown]
# ## Exploration
#
# ε falls linearly from 0.9 to 0.05 over the first 10,000 steps, then stays.

# %%
figures.epsilon_schedule_plot(config, out=figures_dir / "agent-epsilon")

# %%
display(Markdown(narration.epsilon_sentence(config)))

# %% [markdown]
# ## The TD target through the time limit
#
# The 100-step limit truncates an episode; it does not end the task. So the target is
# $y = r + \gamma \max_a Q_{\text{target}}(s', a)$ on **every** transition, the last one of an
# episode included. Below, a network that values every state at $(0.5, 1, 2)$ and a target
# that values it at $(1, 3, -1)$: with $\gamma = 0.9$ the targets are $1 + 0.9 \cdot 3 = 3.7$ and,
# for the truncated step, $0 + 0.9 \cdot 3 = 2.7$, so the loss is $(3.2^2 + 0.7^2)/2 = 5.365$. Had
# the episode *ended* there, that step's target would be its reward alone, 0. The cell calls the
# package's batched `td_loss` (training/update.py), which the engines use: its weights carry a
# leading axis of runs (here one run), which is why each tensor below starts with a 1; the
# reference loop above calls its own one-run form of the same loss.

# %%
from pendulum_dqn.training.update import next_state_values, td_loss

hidden = 4
online = {"w1": torch.zeros(1, 2, hidden), "b1": torch.zeros(1, 1, hidden),
          "w2": torch.zeros(1, hidden, hidden), "b2": torch.zeros(1, 1, hidden),
          "w3": torch.zeros(1, hidden, 3), "b3": torch.tensor([[[0.5, 1.0, 2.0]]])}
target = dict(online, b3=torch.tensor([[[1.0, 3.0, -1.0]]]))
states = torch.tensor([[[0.3, 1.0], [-2.0, 4.0]]])
actions, rewards = torch.tensor([[0, 2]]), torch.tensor([[1.0, 0.0]])
loss = td_loss(online, target, (states, actions, rewards, states.flip(1)), gamma=0.9)
display(Markdown(f"The TD loss of the two transitions: **{numbers.significant(float(loss[0]))}**"))

# %% [markdown]
# ## Two changes the gap study tries: double Q and the Huber loss
#
# **Double Q.** The target's max picks the action the target network values most, and an action can
# come out on top because its estimate happens to be too high: the max of noisy estimates is biased
# upwards, so DQN tends to *overestimate* (van Hasselt et al. 2016). Double DQN lets the online
# network choose the action and the target network value it,
# $y = r + \gamma\, Q_{\text{target}}(s', \arg\max_a Q_{\text{online}}(s', a))$. The package's
# bootstrap value at $s'$, both ways:

# %%
display(Markdown("```python\n" + inspect.getsource(next_state_values) + "```"))

# %% [markdown]
# In the toy networks above the online network prefers action 2 (its value 2), which the target
# network values at −1, while the target network's own best is action 1 (value 3). So the plain
# max bootstraps from 3 and double Q from −1: double Q can only lower the target, never raise it.
# Notebook 04 shows how far each variant's learned values exceed what any policy can earn, and
# notebook 05 tests whether double Q helps.

# %%
next_states = states.flip(1)
bootstrap = {name: next_state_values(online, target, next_states, double_q=flag)[0]
             for name, flag in (("The max", False), ("Double Q", True))}
for name, values in bootstrap.items():
    display(Markdown(f"{name}: {', '.join(numbers.plain(float(v)) for v in values)} for the two "
                     "transitions."))

# %% [markdown]
# **The Huber loss.** The squared TD error's gradient grows with the error, $2\delta$, so one
# transition with a large error (a −100 penalty, a target that just moved) can dominate an update.
# Huber's loss is $\delta^2/2$ for $|\delta| \le 1$ and $|\delta| - 1/2$ beyond, so its gradient
# never exceeds 1 in size (`pendulum_dqn/agent/losses.py`). Each loss and its gradient at a few TD
# errors, by autograd:

# %%
from pendulum_dqn.agent.losses import LOSSES
from pendulum_dqn.analysis.tables import markdown

errors = torch.tensor([0.5, -0.7, 3.2, 10.0], requires_grad=True)
rows = []
for name in ("mse", "huber"):
    values = LOSSES[name](errors)
    (gradient,) = torch.autograd.grad(values.sum(), errors)
    rows.append([name, *(f"{numbers.plain(float(v))} (gradient {numbers.plain(float(g))})"
                         for v, g in zip(values.detach(), gradient))])
display(Markdown(markdown(["loss", *(f"δ = {numbers.plain(float(e))}" for e in errors.detach())],
                          rows)))
huber_loss = td_loss(online, target, (states, actions, rewards, next_states), gamma=0.9,
                     loss="huber")
display(Markdown(f"On the two transitions worked above the Huber loss is "
                 f"**{numbers.significant(float(huber_loss[0]))}**, against the squared error's "
                 f"{numbers.significant(float(loss[0]))}."))

# %% [markdown]
# ## One whole update, written out
#
# Everything above, in the one gradient step that DQN takes at every environment step once its
# buffer holds a minibatch. The network is the one initialised above; the minibatch is 128 of the
# random transitions drawn above; the target network is a copy of the network, as it is right
# after a copy. Then: the TD target, with no gradient through it; Q(s, a) of the actions taken;
# the squared TD error's mean; its gradient by autograd; and one AdamW step, as the course's
# Algorithm 1 does. The second cell runs the package's `dqn_update` (training/update.py, the
# torch engine's step for many runs at once) from the same start and checks that it lands on the
# same weights.

# %%
# 128 random (episode, step) pairs of the buffer filled above; a leading run axis of 1 throughout
episode_of = rng.integers(0, 100, batch_size)
step_of = rng.integers(0, pendulum.horizon, batch_size)
s = torch.tensor(filled.states[episode_of, step_of], dtype=torch.float32)[None]  # (1, 128, 2)
a = torch.tensor(filled.actions[episode_of, step_of])[None]  # (1, 128) the actions taken
r = torch.tensor(filled.rewards[episode_of, step_of], dtype=torch.float32)[None]  # (1, 128)
s_next = torch.tensor(filled.states[episode_of, step_of + 1], dtype=torch.float32)[None]
minibatch = (s, a, r, s_next)
weights = {name: torch.tensor(value)[None].requires_grad_() for name, value in parameters.items()}
frozen = {name: value.detach().clone() for name, value in weights.items()}  # the target network

with torch.no_grad():  # the target is a fixed number: no gradient flows into the target network
    y = r + config.gamma * q_values(frozen, s_next).amax(-1)  # (1, 128) r + γ max Q_target(s′, ·)
predicted = q_values(weights, s).gather(-1, a[..., None])[..., 0]  # (1, 128) Q(s, a), a taken
update_loss = ((predicted - y) ** 2).mean()  # the squared TD error, averaged over the minibatch
optimizer = torch.optim.AdamW(weights.values(), lr=config.learning_rate,
                              weight_decay=config.weight_decay)
optimizer.zero_grad()
update_loss.backward()  # the gradient of the loss with respect to every weight
optimizer.step()

# %%
from pendulum_dqn.training.torch_engine.optimizer import StackedAdamW
from pendulum_dqn.training.update import dqn_update

package = {name: torch.tensor(value)[None].requires_grad_() for name, value in parameters.items()}
stepper = StackedAdamW(list(package.values()), lr=config.learning_rate,
                       weight_decay=config.weight_decay)  # the same AdamW, for R runs at once
package_loss = dqn_update(package, frozen, minibatch, config, stepper.step)
for name in weights:  # the same update, written out and in the package
    torch.testing.assert_close(weights[name], package[name])
with torch.no_grad():  # the same batch, the new weights
    after = float(td_loss(weights, frozen, minibatch, config.gamma)[0])
before = float(update_loss.detach())
display(Markdown(f"The loss on this minibatch: {numbers.significant(before)} before the "
                 f"step (the package's: {numbers.significant(float(package_loss[0]))}) and "
                 f"{numbers.significant(after)} after it. One step at a learning rate of "
                 f"{numbers.setting(config.learning_rate)} moves it little; a run takes one at "
                 f"almost every one of its {numbers.plain(config.episodes * pendulum.horizon)} "
                 "steps."))

# %% [markdown]
# ## Words a run is read with
#
# The short run below already uses two of them. Each is defined once, here, with the numbers the
# study's plan gives it; the notebooks after this one use them in these senses only (05 adds the
# words of a test, 06 phase 2's measures).

# %%
display(Markdown(notebook_tables.words_table("training")))

# %% [markdown]
# ## A short training run
#
# A few seeds of standard DQN, trained together in one call to `train` (on the CPU, the compiled
# kernel of `pendulum_dqn/training/native/`; see the README's Speed section).
#
# It is a check that training runs, not a result: 04's runs train for 1,000 episodes, and this one
# for a few tens. Expect its evaluations to be poor and to jump about: ε has not finished falling
# (the line below says where it ended), the buffer holds only the first few thousand steps, and
# the greedy policy of a network that has seen little can spin the pendulum past the speed limit
# (−100 a step), which pulls an undiscounted return far below zero.

# %%
import time

from pendulum_dqn.storage.study import Study

short = DQNConfig(episodes=episodes, eval_every_episodes=max(1, episodes // 10))
started = time.perf_counter()
results = train([RunSpec("standard", seed, short) for seed in range(seeds)])  # one batch
seconds = time.perf_counter() - started
short_study = Study.from_results(results)
horizon = PendulumConfig().horizon
run_steps = seeds * episodes * horizon
display(Markdown(f"{seeds} runs × {episodes} episodes × {horizon} steps = "
                 f"{numbers.plain(run_steps)} run-steps in {numbers.plain(seconds, 1)} s on one "
                 f"core of this machine, {numbers.plain(round(run_steps / seconds))} a second, its "
                 "evaluations included."))
figures.learning_curves(short_study, "standard", out=figures_dir / "agent-short-run")

# %%
from pendulum_dqn.analysis.ablation import group_collapse

tail, final, best = (short_study.scores("standard", score) for score in ("tail", "final", "best"))
collapsed = group_collapse(short_study, "standard")
# ε at the start of the last episode
last_epsilon = short_study.stacked("standard", "epsilon")[0, -1]
display(Markdown(narration.curves_sentence(tail, final, best, collapsed)
                 + f" ({episodes} episodes only: a check that training runs, not a result. ε ended "
                 f"at {numbers.plain(last_epsilon)}, on its way from "
                 f"{numbers.plain(short.epsilon_start)} to {numbers.plain(short.epsilon_end)}.)"))
# (S, E) each seed's discounted return of each ε-greedy training episode
train_returns = short_study.stacked("standard", "train_discounted_return")
display(Markdown(narration.training_trend_sentence(train_returns, window=min(5, episodes))))

# %% [markdown]
# **How a sentence is made.** A sentence these notebooks print about a result comes from the cell
# itself or from a short function of `pendulum_dqn/analysis/narration.py`, given the numbers the
# cell computes in view (a few are given an episode or a run to read). Each comparison it makes is
# an `if` on those numbers, so the sentence changes with them and cannot contradict them. The one
# just used is below; every notebook ends with a list of its own, each with its file and line.

# %%
display(Markdown(narration.sentence_source(narration.curves_sentence)))

# %% [markdown]
# ## Why replay and a target network: the deadly triad
#
# DQN learns a value by *bootstrapping* (its target holds its own estimate of the next state),
# with a *function approximator* (one network for every state), from *off-policy* data (an older,
# ε-greedy policy gathered it). Sutton and Barto (2018, §11.3) call these three together the
# deadly triad: an update moves the values of states it never sampled, the targets move with
# them, and nothing guarantees that the errors shrink. DQN's two additions each weaken one link,
# and the ablation (04) takes them away one at a time:
#
# - **Replay** mixes many episodes into each minibatch, so successive gradients do not all follow
#   the trajectory the agent is on, and states it has left stay in the data.
# - **The target network** freezes the target between copies, so the regression does not chase
#   the estimate it has just moved.
#
# A third bias remains with both: the max in the target picks the largest of 31 noisy estimates
# and so leans upward. Double Q (above) is its correction, and 04 measures the lean.

# %% [markdown]
# ## Try it
#
# Change one field of `trial` below and run the two cells again: `target_period=1` removes the
# target network, `replay_capacity=128` removes replay's memory, `loss="huber"` swaps the squared
# error for the Huber loss (the gap study's first factor). The cell trains the changed configuration
# beside the course's on the same seeds, for `try_episodes` episodes (300 in a full build: ε has
# finished falling by episode 100, though the study's runs train for longer, as the line under the
# table says). Read the table seed by seed: the two runs of one seed share their start states and
# their first random draws, so where they part, the change made them part. Two seeds still cannot
# separate two configurations (that is what 06's design and 07's tests are for), so expect the
# sentence below to say so unless the change breaks learning outright.

# %%
import dataclasses

# try: dict(replay_capacity=128), dict(loss="huber"), dict(learning_rate=1e-3)
trial = dict(target_period=1)
base = DQNConfig(episodes=try_episodes, eval_every_episodes=max(1, try_episodes // 10))
changed = dataclasses.replace(base, **trial)
configs = {"course": base, "changed": changed}
started = time.perf_counter()
tried = Study.from_results(train([RunSpec(name, seed, config) for name, config in configs.items()
                                  for seed in range(seeds)]))
seconds = time.perf_counter() - started  # both configurations

# %%
display(Markdown(notebook_tables.trial_table(tried, {"course": "the course's final return",
                                                     "changed": "the changed one's"})))
display(Markdown(narration.trial_sentence(tried, "course", "changed")))
print(f"{try_episodes} episodes a run, {numbers.plain(seconds, 1)} s for the {2 * seeds} runs; "
      f"the study's runs train for {numbers.plain(DQNConfig().episodes)}.")

# %% [markdown]
# ## Exercises
#
# Work each out by hand first; the collapsed cells below compute the answers with the package's
# own functions (click a cell's bar to open it).
#
# 1. **The ring.** A buffer of capacity 3 receives the transitions of steps 0 to 4, as above. Which
#    steps does it hold, and in which slots?
# 2. **The TD target by hand.** Recompute the loss of the two transitions above with γ = 0.99
#    instead of 0.9.
# 3. **The end of an episode.** Had the second transition *ended* the task, its target would be its
#    reward alone. What would the loss of the two transitions be then (γ = 0.9)?
# 4. **Exploration.** What is ε after 5,000 steps, and after 20,000? How many random actions,
#    roughly, does a run take in its first 100 episodes?
# 5. **Double Q, by hand and in code.** With the toy networks above and γ = 0.9, what are the two
#    transitions' double-Q targets, and their loss? Then write the target yourself in two lines with
#    `q_values(parameters, states)` (`pendulum_dqn/agent/network.py`, Q over the actions, shape
#    (R, B, 31)): the online network's argmax at s′, then the target network's value of that action.

# %% tags=["answers"] jupyter={"source_hidden": true, "outputs_hidden": true}
from pendulum_dqn.analysis import exercises

ring = BatchedReplay([3], device=torch.device("cpu"))
for step in range(5):
    ring.add(torch.tensor([[step, 0.0]]), torch.tensor([step]), torch.tensor([float(step)]),
             torch.tensor([[step + 1.0, 0.0]]))
held = [int(reward) for reward in ring.transitions(0)[2]]  # each transition's reward is its step
batch = (states, torch.tensor([[0, 2]]), torch.tensor([[1.0, 0.0]]), next_states)
# (2,) each: r, and Q(s, a) of the taken actions
rewards, q_taken = batch[2][0].numpy(), np.array([0.5, 2.0])
next_max = q_values(target, next_states).max(-1).values[0].numpy()  # (2,) max_a Q_target(s′, a)
errors = rewards + 0.9 * next_max - q_taken  # (2,) the TD errors of the loss above
# had the second transition ended the task, its target would be r alone
ended_errors = rewards + 0.9 * next_max * np.array([1.0, 0.0]) - q_taken
loss_099 = float(td_loss(online, target, batch, gamma=0.99)[0])
display(Markdown(exercises.numbered([
    exercises.ring_answer(held),
    exercises.targets_answer(loss_099, rewards, next_max, 0.99),
    exercises.terminal_answer(float(np.mean(ended_errors ** 2)), ended_errors, errors)])))

# %% tags=["answers"] jupyter={"source_hidden": true, "outputs_hidden": true}
from pendulum_dqn.agent.schedules import epsilon_at

epsilons = {5_000: epsilon_at(5_000, config), 20_000: epsilon_at(20_000, config)}
random_actions = sum(epsilon_at(step, config) for step in range(100 * 100))  # 100 episodes
display(Markdown(exercises.numbered([
    exercises.exploration_answer(epsilons, config.epsilon_anneal_steps, 100, 100 * 100,
                                 random_actions)], start=4)))

# %% tags=["answers"] jupyter={"source_hidden": true, "outputs_hidden": true}
# the online network chooses the action at s′, (1, 2, 1), and the target network values it
chosen = q_values(online, next_states).argmax(-1, keepdim=True)
chosen_values = q_values(target, next_states).gather(-1, chosen)[..., 0]  # (1, 2)
double_targets = batch[2] + 0.9 * chosen_values
double_loss = float(td_loss(online, target, batch, gamma=0.9, double_q=True)[0])
by_hand = float(np.mean((q_taken - double_targets[0].numpy()) ** 2))
np.testing.assert_allclose(double_loss, by_hand, rtol=1e-6)
display(Markdown(exercises.numbered([
    exercises.double_q_answer(int(chosen[0, 0, 0]), float(chosen_values[0, 0]),
                              double_targets[0].numpy(), double_loss, float(loss[0]))], start=5)))

# %% [markdown]
# ## What to take away
#
# - DQN regresses Q(s, a) on the target r + γ max_a Q_target(s′, a), on every step: the time
#   limit truncates an episode, it does not end the task.
# - Replay draws each minibatch from many episodes; without it a batch follows one stretch of one
#   trajectory. The target network holds the regression target still between copies.
# - The max in the target leans upward. Double Q lets the online network choose the action and the
#   target network value it.

# %% [markdown]
# ## Where this notebook's sentences are made
#
# Each generated sentence above comes from a short function of the package, given the numbers its
# cell computed. The collapsed cell below lists each one with its file and line (click its bar to
# open it): open the file there to read every `if` that chooses a word (02 prints one in full).

# %% tags=["rules"] jupyter={"source_hidden": true, "outputs_hidden": true}
display(Markdown(narration.sentence_index(
    narration.curves_sentence, narration.epsilon_sentence, narration.training_trend_sentence,
    narration.trial_sentence)))
