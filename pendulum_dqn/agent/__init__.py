"""The learners' pieces. May import ``env`` only.

- ``reference``: DQN for one run in one file, the course's Algorithm 1: the reference implementation
- ``config``: the DQN hyperparameters with their sources, and the four ablation variants
- ``losses``: the registry of TD losses, the one place a new loss is added
- ``factors``: the gap study's six factors and its cells' configs
- ``network``: R Q-networks as stacked weight tensors
- ``replay``: R replay ring buffers in one tensor
- ``schedules``: ε, learning starts, target copies and evaluations as functions of the step
- ``streams``: every random number a run uses, from its seed alone
- ``tabular``: the Q table's grid and config, and a table's greedy policy
"""
