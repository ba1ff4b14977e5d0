"""Results on disk. May import ``env``, ``agent`` and ``training``.

- ``store``: run files and study manifests
- ``atomic``: writes that leave the old file or the new one, never half of one
- ``locking``: one writer at a time
- ``study``: a saved study read back as arrays with a seed axis, and the protocol's scores
- ``policy``: a run's greedy policy, a network's or a table's, as a function of states (``run_policy``, ``load_policy``)
"""
