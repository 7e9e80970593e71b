"""The benchmark commands (``qpbench bench ...``): speed measured in one run, printed as ratios."""
