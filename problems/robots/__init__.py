"""Robot models built with Pinocchio from the book's DH tables."""

from .dh import DHTable, KeyPoint, build_model
from .iiwa import iiwa
from .jaco2 import jaco2
from .planar4 import planar4
from .robot import LengthParameter, Robot

__all__ = ["DHTable", "KeyPoint", "LengthParameter", "Robot", "build_model", "iiwa", "jaco2", "planar4"]
