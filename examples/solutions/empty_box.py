"""Solution of ``chN-empty-box``: with ``lb = ub = 0`` the only candidate is ``theta_dot = 0``, and
every chapter's first problem asks its equality rows for a nonzero ``b``: no point is feasible."""

ANSWER = "primal_infeasible"
