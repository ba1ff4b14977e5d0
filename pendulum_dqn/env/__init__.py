"""The pendulum: its equations, rewards and resets, in forms that share them. This is the
bottom part: it imports nothing else of the package.

- ``dynamics``: the constants, actions, rewards, resets and RK4 on NumPy arrays or torch tensors of any batch shape
- ``batched_env``: N pendulums stepped at once in torch, with resets and truncation
- ``solve_ivp_env``: the course's per-step ``solve_ivp`` integration, kept as the independent reference
- ``gym_env``: the Gymnasium environment and its frames
- ``vector_env``: the batched simulator as a Gymnasium ``VectorEnv``
"""
