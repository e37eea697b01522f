"""The solvers of one gait NLP's rounds (``nlp.GaitNlp``): CasADi's SQP method (limited-memory
BFGS, DAQP for the dense QPs) first, IPOPT from the same start where SQP stops short, cold or
warm started from a previous solution's primal and dual values.
"""

from __future__ import annotations

import casadi as ca


class RoundSolvers:
    """The solvers of one NLP (``problem``: CasADi's x, p, f and g), each limited to
    ``max_iterations``: ``sqp``, ``ipopt`` (a cold start) and ``warm_ipopt`` (a warm start)."""

    def __init__(self, problem: dict, max_iterations: int):
        # SQP first: with 4 variables and ~130 rows, IPOPT spends ~1.2 ms of every iteration in
        # its own machinery (MUMPS on the KKT system), as long as the NLP's functions take; an
        # SQP step is one small dense QP (DAQP, tens of microseconds).  DAQP, through CasADi, does
        # not report a QP without a feasible step (it returns a useless one), so ``GaitNlp.solve``
        # starts where the linearisation has one: s at the lowest margin, kinematic rows met.
        # Where SQP stops short anyway, IPOPT solves the round from the same start (``solve``).
        # Tolerances: 1e-7 m (or rad) of infeasibility is a tenth of the dense re-check's 1e-6
        # threshold; tighter ones move the margins by < 5e-7 m and only polish the multipliers.
        sqp = {
            "qpsol": "daqp",
            "hessian_approximation": "limited-memory",
            "max_iter": max_iterations,
            "tol_pr": 1e-7,
            "tol_du": 1e-4,
            "qpsol_options": {"error_on_fail": False},
            "print_header": False,
            "print_iteration": False,
            "print_status": False,
            "print_time": False,
            "calc_lam_p": False,
        }
        self.sqp = ca.nlpsol("gait_sqp", "sqpmethod", problem, sqp)
        ipopt = {
            "max_iter": max_iterations,
            "tol": 1e-8,
            "acceptable_tol": 1e-6,
            "sb": "yes",
            "print_level": 0,
            "mu_strategy": "adaptive",
            "hessian_approximation": "limited-memory",
        }
        self.ipopt = ca.nlpsol(
            "gait", "ipopt", problem, {"ipopt": ipopt, "print_time": False, "calc_lam_p": False}
        )
        # A warm start (previous primal and dual values) wants a small initial barrier parameter.
        warm = {
            **ipopt,
            "warm_start_init_point": "yes",
            "mu_init": 1e-5,
            "warm_start_bound_push": 1e-6,
            "warm_start_mult_bound_push": 1e-6,
        }
        self.warm_ipopt = ca.nlpsol(
            "gait_warm",
            "ipopt",
            problem,
            {"ipopt": warm, "print_time": False, "calc_lam_p": False},
        )

    def solve(self, x, p, lbx, ubx, lbg, ubg, duals) -> tuple[dict, dict, int]:
        """One solve with the ZMP rows fixed: SQP, then IPOPT from the same start where SQP
        does not converge (its line search can stall on this minimax problem from a poor start);
        (solution, the last solver's stats, iterations of both)."""
        arguments = {} if duals is None else {"lam_x0": duals[0], "lam_g0": duals[1]}
        bounds = {"lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        solution = self.sqp(x0=x, p=p, **bounds, **arguments)
        stats = self.sqp.stats()
        iterations = int(stats["iter_count"])
        if not stats["success"]:
            ipopt = self.ipopt if duals is None else self.warm_ipopt
            solution = ipopt(x0=x, p=p, **bounds, **arguments)
            stats = ipopt.stats()
            iterations += int(stats["iter_count"])
        return solution, stats, iterations
