"""Robot models built with Pinocchio from the book's DH tables."""

from qpbench.problems.robots.dh import DHTable, KeyPoint, build_model
from qpbench.problems.robots.iiwa import iiwa
from qpbench.problems.robots.jaco2 import jaco2
from qpbench.problems.robots.planar4 import planar4
from qpbench.problems.robots.robot import LengthParameter, Robot

__all__ = ["DHTable", "KeyPoint", "LengthParameter", "Robot", "build_model", "iiwa", "jaco2", "planar4"]
