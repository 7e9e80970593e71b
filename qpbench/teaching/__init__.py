"""Exercises that qpbench grades: a student's function, certified on a chapter's problems.

``grade(name, answer)`` runs the exercise ``name`` of :data:`EXERCISES` on the answer (a
function, or a value where the exercise asks for one) and returns a :class:`Grade`: correct, or
what is wrong, named as qpbench names it (the constraint block and row, the KKT field that
fails, the entry of the state)::

    from qpbench.teaching import grade
    print(grade("ch4-obstacle-row", obstacle_row))

Every chapter has the exercises ``chN-euler-step`` (the projection network's explicit-Euler step,
run to its equilibrium and certified) and ``chN-empty-box`` (predict the status of the chapter's
QP with its joint-velocity box shrunk to zero); chapter 4 also ``ch4-obstacle-row`` (one row of
(4.9)). Solutions are in ``examples/solutions``.
"""

from .grade import EXERCISES, Grade, grade

__all__ = ["EXERCISES", "Grade", "grade"]
