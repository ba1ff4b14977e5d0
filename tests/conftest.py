"""Shared test settings: one intra-op thread, so timings and bitwise checks are stable."""

import torch

torch.set_num_threads(1)
