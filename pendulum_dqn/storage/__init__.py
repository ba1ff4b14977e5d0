"""Results on disk: run files and study manifests (``store``), atomic writes (``atomic``),
single-writer locks (``locking``), a saved study read back as arrays (``study``) and a
run's greedy policy (``policy``). May import ``env``, ``agent`` and ``training``.
"""
