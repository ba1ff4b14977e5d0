"""Reference points for DQN: tabular Q-learning and the optimal controller of the known model.

``model`` discretizes the pendulum on a periodic grid, ``value_iteration`` solves it and
gives the lookahead policy, ``q_learning`` learns a table from the same random streams
as DQN, and ``results`` runs and saves both. May import ``env``, ``agent``, ``storage`` and
``analysis``; nothing but ``pipeline`` imports it.
"""
