"""The pendulum: its equations, rewards and resets, in three forms that share them.

``dynamics`` holds the equations (RK4 on NumPy arrays or torch tensors of any batch
shape); ``batched_env`` wraps them with resets and truncation for many pendulums at once;
``reference_env`` is the course's per-step ``solve_ivp`` integration, kept as the
independent reference; ``gym_env`` is the Gymnasium environment. This is the bottom
part: it imports nothing else of the package.
"""
