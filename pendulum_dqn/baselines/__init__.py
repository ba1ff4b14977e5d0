"""Reference points for DQN: tabular Q-learning and the optimal controller of the known model.
May import ``env``, ``agent``, ``training``, ``storage`` and ``analysis``; nothing but ``pipeline`` imports it.

- ``q_learning``: tabular Q-learning, from the same random streams as DQN, through the same protocol
- ``model``: the known model on a periodic grid
- ``value_iteration``: the optimal controller and its lookahead policy
- ``ceiling``: E[V*(s₀)] over the reset distribution by quadrature, and its convergence
- ``finite_horizon``: the 100-step optimum of start states by backward induction, extrapolated over grids
- ``results``: running and saving the baselines, and the optimum's scores
"""
