"""Pieces of the chapters' QPs that no robot owns: joint-limit boxes, obstacles, class-K rates, paths, surfaces."""
