"""Model predictive control of a unicycle along a reference (CasADi, multiple shooting, built once)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from world.geometry import Pose
from world.stopping import signals_held


@dataclass(frozen=True)
class MPCSettings:
    """Horizon, limits and weights of the tracking MPC. The cop may drive up to 0.5 m/s (faster
    than the testbed's 0.2 m per 1 s frame); reversing is allowed but slower."""

    intervals: int = 20  # shooting intervals of the prediction
    dt: float = 0.1  # s per interval: a 2 s horizon at the 10 Hz control rate
    v_max: float = 0.5  # m/s
    v_min: float = -0.2  # m/s
    w_max: float = 2.0  # rad/s
    q_position: float = 10.0  # per m^2, every stage
    q_heading: float = 0.5  # on 1 - cos(heading error)
    q_terminal: float = 30.0  # position weight of the last state
    r_v: float = 0.05
    r_w: float = 0.05
    r_dv: float = 2.0  # on changes of v between intervals (and from the last command)
    r_dw: float = 0.2
    sqp_max_iter: int = 20
    sqp_tol_du: float = 1e-4  # stationarity tolerance of the fast solver (feasibility stays at 1e-6)
    ipopt_max_iter: int = 60


@dataclass(frozen=True)
class MPCSolution:
    """One solve: the command to apply now, the predicted states (N+1, 3) and controls (N, 2),
    which solver produced it ('sqpmethod', 'ipopt', or 'fallback' = previous plan or hold)."""

    command: tuple[float, float]
    states: np.ndarray
    controls: np.ndarray
    solver: str
    solve_ms: float

    @property
    def success(self) -> bool:
        return self.solver != "fallback"


def _unicycle(x: ca.SX, u: ca.SX) -> ca.SX:
    return ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1])


def _solved(solver: ca.Function, args: dict[str, Any]) -> dict[str, np.ndarray] | None:
    """The solver's solution and multipliers as flat arrays; None when the solve failed.

    CasADi takes a stop signal that comes while it works (in a solve, or in its conversion of a
    result, which calls back into Python) for a failure of its own, and the run would go on: the
    signals wait the few milliseconds until its part is over."""
    with signals_held():
        try:
            out = solver(**args)
            if not bool(solver.stats().get("success", False)):
                return None
            return {k: np.asarray(out[k], dtype=float).reshape(-1) for k in ("x", "lam_x", "lam_g")}
        except RuntimeError:
            return None


class MPC:
    """Tracks a reference of N+1 poses (x, y, yaw) from the current state.

    The NLP is built once with parameters for the state, the reference and the last command; the
    fast solver (sqpmethod + qrqp) runs first, warm-started from the shifted last solution; when it
    fails to converge, IPOPT solves it; when that fails too, the previous plan (or a stop) is used.
    `solve` never raises for a failed solve.
    """

    def __init__(self, settings: MPCSettings | None = None) -> None:
        self.settings = s = settings or MPCSettings()
        n = s.intervals
        X = ca.SX.sym("X", 3, n + 1)
        U = ca.SX.sym("U", 2, n)
        x0 = ca.SX.sym("x0", 3)
        ref = ca.SX.sym("ref", 3, n + 1)
        u_last = ca.SX.sym("u_last", 2)
        cost = ca.SX(0)
        g = [X[:, 0] - x0]
        for k in range(n):
            xk, uk = X[:, k], U[:, k]
            k1 = _unicycle(xk, uk)
            k2 = _unicycle(xk + s.dt / 2 * k1, uk)
            k3 = _unicycle(xk + s.dt / 2 * k2, uk)
            k4 = _unicycle(xk + s.dt * k3, uk)
            g.append(X[:, k + 1] - (xk + s.dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)))
            prev = u_last if k == 0 else U[:, k - 1]
            du = uk - prev
            cost += s.r_v * uk[0] ** 2 + s.r_w * uk[1] ** 2 + s.r_dv * du[0] ** 2 + s.r_dw * du[1] ** 2
        for k in range(1, n + 1):
            e = X[:2, k] - ref[:2, k]
            weight = s.q_terminal if k == n else s.q_position
            cost += weight * ca.sumsqr(e) + s.q_heading * (1 - ca.cos(X[2, k] - ref[2, k]))
        w = ca.vertcat(ca.vec(X), ca.vec(U))
        p = ca.vertcat(x0, ca.vec(ref), u_last)
        nlp = {"x": w, "p": p, "f": cost, "g": ca.vertcat(*g)}
        self._n_x = 3 * (n + 1)
        lbx = np.full(w.shape[0], -np.inf)
        ubx = np.full(w.shape[0], np.inf)
        lbx[self._n_x :: 2], ubx[self._n_x :: 2] = s.v_min, s.v_max
        lbx[self._n_x + 1 :: 2], ubx[self._n_x + 1 :: 2] = -s.w_max, s.w_max
        self._bounds = {"lbx": lbx, "ubx": ubx, "lbg": 0.0, "ubg": 0.0}
        quiet: dict[str, Any] = {"print_time": False, "error_on_fail": False}
        sqp_options: dict[str, Any] = {
            **quiet,
            "qpsol": "qrqp",
            "qpsol_options": {"print_iter": False, "print_header": False, "error_on_fail": False},
            "print_header": False,
            "print_iteration": False,
            "print_status": False,
            "max_iter": s.sqp_max_iter,
            "convexify_strategy": "regularize",
            "tol_du": s.sqp_tol_du,
        }
        ipopt_options: dict[str, Any] = {
            **quiet,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "max_iter": s.ipopt_max_iter,
                "warm_start_init_point": "yes",
            },
        }
        with signals_held():  # as in a solve (_solved): CasADi would take a stop signal for its own fault
            self._sqp = ca.nlpsol("mpc_sqp", "sqpmethod", nlp, sqp_options)
            self._ipopt = ca.nlpsol("mpc_ipopt", "ipopt", nlp, ipopt_options)
        self.reset()

    def reset(self) -> None:
        """Forget the warm start and the last command (a new episode)."""
        self._guess: np.ndarray | None = None
        self._lam_x: np.ndarray | None = None
        self._lam_g: np.ndarray | None = None
        self._plan: np.ndarray | None = None  # controls of the last good solution, (N, 2)
        self._plan_age = 0
        self._u_last = np.zeros(2)
        self.failures = {"sqpmethod": 0, "ipopt": 0}
        # Solves that did not come from the fast solver, by what stood in: IPOPT, the rest of the
        # previous plan, or a stop.
        self.fallbacks = {"ipopt": 0, "previous_plan": 0, "stop": 0}

    def _initial_guess(self, state: np.ndarray, reference: np.ndarray) -> np.ndarray:
        n = self.settings.intervals
        if self._guess is None:
            xs = reference.copy()
            xs[0] = state
            # Keep the guessed headings close to the state's (no 2 pi jumps).
            xs[:, 2] = state[2] + (xs[:, 2] - state[2] + np.pi) % (2 * np.pi) - np.pi
            return np.concatenate([xs.reshape(-1), np.zeros(2 * n)])
        xs = self._guess[: self._n_x].reshape(n + 1, 3)
        us = self._guess[self._n_x :].reshape(n, 2)
        xs = np.vstack([xs[1:], xs[-1:]])
        xs[:, 2] += 2 * np.pi * np.round((state[2] - xs[0, 2]) / (2 * np.pi))  # yaw may have wrapped
        xs[0] = state
        us = np.vstack([us[1:], us[-1:]])
        return np.concatenate([xs.reshape(-1), us.reshape(-1)])

    def solve(
        self,
        state: Pose | np.ndarray,
        reference: np.ndarray,
        last_command: tuple[float, float] | None = None,
    ) -> MPCSolution:
        """Plan from `state` (x, y, yaw) along `reference` (N+1, 3) of poses at the MPC's dt.
        `last_command` is the (v, w) applied until now (default: this MPC's last output)."""
        s = self.settings
        n = s.intervals
        start = time.perf_counter()
        x0 = np.asarray(state, dtype=float).reshape(3)
        ref = np.asarray(reference, dtype=float)
        if ref.shape != (n + 1, 3):
            raise ValueError(f"reference must have shape {(n + 1, 3)}, got {ref.shape}")
        guess = self._initial_guess(x0, ref)
        if last_command is not None:
            self._u_last = np.asarray(last_command, dtype=float)
        p = np.concatenate([x0, ref.reshape(-1), self._u_last])
        for name, solver in (("sqpmethod", self._sqp), ("ipopt", self._ipopt)):
            args: dict[str, Any] = {"x0": guess, "p": p, **self._bounds}
            if self._lam_x is not None:
                args["lam_x0"], args["lam_g0"] = self._lam_x, self._lam_g
            solved = _solved(solver, args)
            ok = solved is not None and bool(np.all(np.isfinite(solved["x"])))
            if ok:
                assert solved is not None
                sol = solved["x"]
                self._guess = sol
                self._lam_x, self._lam_g = solved["lam_x"], solved["lam_g"]
                controls = sol[self._n_x :].reshape(n, 2)
                controls[:, 0] = np.clip(controls[:, 0], s.v_min, s.v_max)
                controls[:, 1] = np.clip(controls[:, 1], -s.w_max, s.w_max)
                self._plan, self._plan_age = controls, 0
                if name == "ipopt":
                    self.fallbacks["ipopt"] += 1
                return self._finish(controls, sol[: self._n_x].reshape(n + 1, 3), name, start)
            self.failures[name] += 1
        # Both solvers failed: the rest of the previous plan, else stop; drop the warm start.
        self._guess = self._lam_x = self._lam_g = None
        self._plan_age += 1
        if self._plan is not None and self._plan_age < n:
            controls = np.vstack([self._plan[self._plan_age :], np.zeros((self._plan_age, 2))])
            self.fallbacks["previous_plan"] += 1
        else:
            controls = np.zeros((n, 2))
            self.fallbacks["stop"] += 1
        return self._finish(controls, self.rollout(x0, controls), "fallback", start)

    def _finish(self, controls: np.ndarray, states: np.ndarray, solver: str, start: float) -> MPCSolution:
        command = (float(controls[0, 0]), float(controls[0, 1]))
        self._u_last = np.array(command)
        return MPCSolution(command, states, controls, solver, (time.perf_counter() - start) * 1e3)

    def rollout(self, state: np.ndarray, controls: np.ndarray) -> np.ndarray:
        """States (N+1, 3) of the unicycle under `controls` (Euler, at the MPC's dt)."""
        dt = self.settings.dt
        xs = [np.asarray(state, dtype=float)]
        for v, w in controls:
            x, y, th = xs[-1]
            xs.append(np.array([x + dt * v * math.cos(th), y + dt * v * math.sin(th), th + dt * w]))
        return np.array(xs)
