"""What the results say: greedy rollouts and state-space maps (``evaluation``), statistics
over seeds (``statistics``), the agents a figure shows (``views``), one function per
figure (``figures``) and the ablation table (``tables``). May import ``env``, ``agent``,
``training`` and ``storage``.
"""
