"""Experiments over the chapters: claims, errata demonstrations, closed-loop runs, studies and sweeps, convergence."""
