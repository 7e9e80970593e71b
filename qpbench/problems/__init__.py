"""The book as qpbench runs it, one subpackage per concern, each importing only those below it.

``experiments`` and ``suites`` (over the chapters) > ``book`` (the one list of chapters) >
``ch1`` ... ``ch6`` (independent of each other) > ``chapter`` (what a chapter is: record, claims,
random instances) > ``loop`` (scenario contract, trajectory, the closed-loop engine) >
``robots`` > ``blocks`` (joint limits, obstacles, class-K rates, paths, surfaces).
"""
