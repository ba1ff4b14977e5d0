"""The commands: ``summary.json`` and the report's LaTeX inputs (``report``), the whole
study end to end (``reproduce``) and the command line (``cli``). It may import every
other part; nothing imports it.
"""
