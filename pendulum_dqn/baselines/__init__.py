"""Reference points for DQN: tabular Q-learning and the optimal controller of the known model."""
