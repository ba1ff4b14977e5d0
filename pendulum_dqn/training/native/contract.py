"""The kernel's contract with :class:`DQNConfig`: which values of each field native/dqn.c (or the
Python around it) implements, and the first field of a config it cannot run."""

from __future__ import annotations

import dataclasses

from ...agent.config import DQNConfig
from ...agent.losses import NATIVE_LOSSES
from .build import HIDDEN_MULTIPLE

EVERY_VALUE = "every value"
KERNEL_FIELDS: dict[str, tuple | str] = {
    "hidden_size": EVERY_VALUE,  # a multiple of HIDDEN_MULTIPLE, checked by unsupported()
    "gamma": EVERY_VALUE, "learning_rate": EVERY_VALUE, "weight_decay": EVERY_VALUE,
    "optimizer": ("adamw", "adam"), "loss": NATIVE_LOSSES, "double_q": (False, True),
    "max_grad_norm": EVERY_VALUE,  # the clip is in C
    "target_period": EVERY_VALUE, "batch_size": EVERY_VALUE, "replay_capacity": EVERY_VALUE,
    # exploration is drawn in Python (agent/streams.py) and handed to the kernel
    "epsilon_start": EVERY_VALUE, "epsilon_end": EVERY_VALUE, "epsilon_schedule": EVERY_VALUE,
    "epsilon_anneal_steps": EVERY_VALUE, "epsilon_decay_steps": EVERY_VALUE,
    # the evaluation protocol is Python's (training/protocol.py); the kernel plays the states it is given
    "episodes": EVERY_VALUE, "eval_every_episodes": EVERY_VALUE, "n_eval_states": EVERY_VALUE,
    "eval_seed": EVERY_VALUE, "n_test_states": EVERY_VALUE, "test_seed": EVERY_VALUE,
    "device": ("cpu",),
}
"""The kernel's contract with :class:`DQNConfig`, field by field: the values native/dqn.c (or the
Python around it) implements, or every value. A field missing here runs on the kernel only at its
default (any other value trains on the torch engine under ``engine='auto'``), and
tests/test_native.py fails until it is declared: a new field is never silently ignored. A new
loss or optimizer is C code before the kernel can run it."""
def unsupported(config: DQNConfig) -> str | None:
    """The first field of ``config`` the kernel cannot run, as "loss='cauchy' (the kernel has
    'mse', 'huber')"; None when it runs the config."""
    for field in dataclasses.fields(config):
        value = getattr(config, field.name)
        values = KERNEL_FIELDS.get(field.name)
        if values is None:
            if value != field.default:
                return (f"{field.name}={value!r} (a field the kernel does not declare in KERNEL_FIELDS: it runs "
                        f"only the default, {field.default!r})")
        elif values != EVERY_VALUE and value not in values:
            return f"{field.name}={value!r} (the kernel has {', '.join(repr(v) for v in values)})"
    if config.hidden_size % HIDDEN_MULTIPLE:
        return f"hidden_size={config.hidden_size} (the kernel needs a multiple of {HIDDEN_MULTIPLE})"
    return None
