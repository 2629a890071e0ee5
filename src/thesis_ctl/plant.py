"""The plant beyond the rigid body: joint friction with stiction, effort limits, energy balance.

Plant model (interfaces.md #2)::

    M(q) q̈ + C(q, q̇) q̇ + g(q) = sat(τ) + τ_d + τ_f,
    τ_f = −B q̇ − F_c s,   s_i = sgn(q̇_i) if q̇_i ≠ 0,   s_i ∈ [−1, 1] if q̇_i = 0 (stiction),

with B = diag(b), F_c = diag(f_c) the URDF's ``<dynamics damping friction>`` (Pinocchio parses
them into ``model.damping`` / ``model.friction``; its ABA ignores them) and ``sat`` the clip at
the URDF effort limits when ``torque_limits=True`` (joints without a finite positive limit are
not clipped).

One fixed step h from t_k (:class:`JointFriction`):

1. **Stick or slip** (at the step's first stage, with the law's torque at t_k). A joint with
   f_c > 0 and q̇_i = 0 *exactly* is at rest. With τ̄ = τ − h(q, q̇) − B q̇ − F_c s (the moving
   joints' Coulomb terms) the resting set C obeys M q̈ = τ̄ + E_C λ with, per joint i ∈ C,
   |λ_i| ≤ f_c,i; q̈_i = 0 while |λ_i| < f_c,i; q̈_i λ_i ≤ 0 at the bound (friction opposes the
   slip). These are the KKT conditions of λ = argmin ½ λᵀ(M⁻¹)_CC λ + ((M⁻¹τ̄)_C)ᵀλ over the
   box (maximal dissipation); solved exactly when every joint sticks, else by projected
   Gauss–Seidel. A joint at the bound with q̈_i ≠ 0 slips along q̈_i (s_i = −sgn λ_i); the rest
   stick: during the step they are held by the constraint q̈_S = 0 (their q̇ stays exactly 0: no
   creep), the moving joints keep their s.
2. **Exponential integrator with exact damping** (ETDRK4, Cox & Matthews 2002, in the φ-function
   form of Hochbruck & Ostermann 2010). ẋ = A x + N(t, x) with A the linear part q̇ = v,
   v̇ = −M(q_k)⁻¹ B v on the moving joints, frozen at the step's start, and N the rest (rigid body,
   law, Coulomb, and the change of M(q)⁻¹B within the step, which is O(h) small). The φ-functions
   of A are evaluated exactly in the modal basis of the symmetric-definite pencil (B, M_FF)
   (Cholesky M_FF = L Lᵀ, eigenvectors of L⁻¹ B L⁻ᵀ), so damping of any stiffness is integrated
   stably (dt·b·(M⁻¹)_ii ≈ 15 on xarm7 at 1 ms, far past explicit RK4's limit ≈ 2.8) and
   exactly for its frozen part, a constant force gives the exact terminal velocity, and the
   scheme stays 4th order in h (a split first order in the damping does not). Method "euler"
   becomes exponential Euler (ETD1). This is the role of MuJoCo's implicit integrators, which
   solve (M + h B) systems — first order; here the damping flow is exact.
3. **Stop events.** A moving joint with f_c > 0 whose velocity has changed sign over the step
   stopped inside it: its q̇ is set to 0 by the M-orthogonal projection onto {q̇_Z = 0, q̇_S = 0}
   (an impulse on the stopping joints Z and the held joints S, which stay at rest; kinetic energy
   can only decrease) and it is at rest for step 1 of the next step.

Tolerances: breakaway and stop instants are resolved to one step h (events are not located
inside a step); a joint at rest under |net torque| ≤ f_c stays at rest exactly (q̇ = 0 to the
bit); the stop impulse is at most the change of momentum of one step.

The energy check (:class:`EnergyCheck`) uses the same bookkeeping: over a step with no input
power, E(t_k+1) − E(t_k) + ∫ (q̇ᵀ B q̇ + f_cᵀ (s∘q̇)) dt ≤ tolerance, the dissipation integral by
Simpson's rule on the step's stages, the tolerance the step's own integration error (estimated by
step doubling, only when the cheap test fails) plus rounding at the energy's magnitude and the
uncertainty of the dissipation quadrature.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from thesis_ctl.errors import ConfigError, SimulationDiverged

__all__ = ["EnergyCheck", "JointFriction", "TorqueSaturation", "phi_functions"]

_INV_FACT = [1.0 / math.factorial(j) for j in range(8)]


def phi_functions(z: np.ndarray, kmax: int) -> np.ndarray:
    """φ_0(z) … φ_kmax(z), elementwise: φ_0 = eᶻ, φ_{k+1}(z) = (φ_k(z) − 1/k!) / z.

    Where |z| < 1/2: φ_kmax by its Taylor series Σ_j zʲ / (j + kmax)! (Horner, 16 terms), then
    down by φ_k = 1/k! + z φ_{k+1} (no cancellation); elsewhere up from eᶻ by the recursion.
    Returns an array of shape (kmax + 1, len(z)).
    """
    z = np.asarray(z, dtype=float).ravel()
    out = np.empty((kmax + 1, z.size))
    small = np.abs(z) < 0.5
    if small.any():
        zs = z[small]
        acc = np.full(zs.shape, 1.0 / math.factorial(kmax + 16))
        for j in range(15, -1, -1):
            acc = acc * zs + 1.0 / math.factorial(kmax + j)
        out[kmax, small] = acc
        for k in range(kmax - 1, -1, -1):
            acc = _INV_FACT[k] + zs * acc
            out[k, small] = acc
    if not small.all():
        zb = z[~small]
        f = np.exp(zb)
        out[0, ~small] = f
        for k in range(kmax):
            f = (f - _INV_FACT[k]) / zb
            out[k + 1, ~small] = f
    return out


@functools.lru_cache(maxsize=8)
def _lower(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.tril_indices(n, -1)


def _sym_crba(model, data, q) -> np.ndarray:
    """M(q), both triangles (Pinocchio's CRBA fills the upper one)."""
    M = np.array(pin.crba(model, data, q))
    il = _lower(M.shape[0])
    M[il] = M.T[il]
    return M


class _Modes:
    """φ_j(sA) for the frozen linear part A (q̇ = v, v̇ = −M_FF⁻¹ B_FF v on the free joints F)."""

    def __init__(self, n: int, M: np.ndarray, b: np.ndarray, free: np.ndarray, h: float):
        self.n = n
        self.F = F = np.flatnonzero(free)
        self.S = np.flatnonzero(~free)
        if F.size:
            L = np.linalg.cholesky(M[np.ix_(F, F)])
            Linv = np.linalg.solve(L, np.eye(F.size))
            lam, U = np.linalg.eigh(Linv @ (b[F][:, None] * Linv.T))
            lam = np.maximum(lam, 0.0)
            self.P = Linv.T @ U
            self.Pinv = U.T @ L.T
            self.mu = -lam
        else:
            self.P = self.Pinv = np.zeros((0, 0))
            self.mu = np.zeros(0)
        self.rho = float(lam.max()) if F.size else 0.0  # fastest damping rate, 1/s
        self.h = h
        m = self.mu.size
        both = phi_functions(np.concatenate((h * self.mu, 0.5 * h * self.mu)), 4)
        self.ph = {h: both[:, :m], 0.5 * h: both[:, m:]}

    def apply(self, j: int, s: float, x: np.ndarray) -> np.ndarray:
        """φ_j(sA) x for x = [q, v, z] (z and the held joints: multiplied by φ_j(0) = 1/j!)."""
        n, F, S = self.n, self.F, self.S
        ph = self.ph[s]
        out = _INV_FACT[j] * x
        xv = x[n : 2 * n]
        if F.size:
            w = self.Pinv @ xv[F]
            out[F] += s * (self.P @ (ph[j + 1] * w))
            out[n + F] = self.P @ (ph[j] * w)
        if S.size:
            out[S] += s * _INV_FACT[j + 1] * xv[S]
        return out

    def combine(self, s: float, terms: list) -> np.ndarray:
        """Σ c φ_j(sA) x over ``terms`` = [(j, c, x), ...] (as :meth:`apply`, batched)."""
        n, F, S = self.n, self.F, self.S
        ph = self.ph[s]
        out = sum(c * _INV_FACT[j] * x for j, c, x in terms)
        assert isinstance(out, np.ndarray)
        if F.size:
            W = self.Pinv @ np.stack([x[n + F] for _, _, x in terms], axis=1)
            wv = sum(c * ph[j] * W[:, i] for i, (j, c, _) in enumerate(terms))
            wq = sum(c * ph[j + 1] * W[:, i] for i, (j, c, _) in enumerate(terms))
            out[F] += s * (self.P @ wq)
            out[n + F] = self.P @ wv
        if S.size:
            for j, c, x in terms:
                out[S] += s * c * _INV_FACT[j + 1] * x[n + S]
        return out

    def nonlinear(self, x: np.ndarray, f: np.ndarray) -> np.ndarray:
        """N = f − A x (its q part is exactly 0: q̇ = v is all linear)."""
        n, F = self.n, self.F
        N = f.copy()
        N[:n] -= x[n : 2 * n]
        if F.size:
            N[n + F] -= self.P @ (self.mu * (self.Pinv @ x[n + F]))
        return N


class JointFriction:
    """Viscous and Coulomb joint friction with stiction, and the plant step that integrates it.

    Parameters
    ----------
    plant
        The true arm; its :attr:`~thesis_ctl.robot.Robot.damping` and
        :attr:`~thesis_ctl.robot.Robot.friction` (copied here, fixed for the run).

    Notes
    -----
    See the module docstring for the model, the stick/slip rule, the integrator and the
    tolerances. ``active`` is False for an arm without damping or friction (the thesis arms):
    the simulator then keeps its plain RK4 path, bit for bit.
    """

    def __init__(self, plant: Any):
        b = np.asarray(plant.damping, dtype=float)
        fc = np.asarray(plant.friction, dtype=float)
        for name, arr in (("damping", b), ("friction", fc)):
            if not np.all(np.isfinite(arr)) or np.any(arr < 0):
                bad = int(np.flatnonzero(~(np.isfinite(arr) & (arr >= 0)))[0])
                raise ConfigError(
                    f"{plant.name}: joint {plant.joint_names[bad]!r} has <dynamics {name}="
                    f"{arr[bad]!r}>: must be finite and ≥ 0 (a negative value is an energy source)"
                )
        self.n = len(b)
        self.b = b
        self.fc = fc
        self.coulomb = fc > 0
        self.active = bool(np.any(b > 0) or np.any(self.coulomb))
        self.s = np.zeros(self.n)  # sign of the Coulomb term of each moving joint, this step
        self.fs = np.zeros(self.n)  # F_c s
        self.stuck = np.zeros(self.n, dtype=bool)
        self.pending = False
        self.last = (self.s, self.fs, self.stuck)
        self.rho = 0.0  # fastest damping rate of the last step's modes, 1/s
        self.stops = 0  # stop events (diagnostics)
        self.breakaways = 0

    # ------------------------------------------------------------------ mode
    def start(self, v: np.ndarray) -> None:
        """Set the mode for a step starting at velocity v (resting joints decided at stage 1)."""
        s = np.sign(v) * self.coulomb
        self.s = s
        self.fs = self.fc * s
        self.stuck = self.coulomb & (v == 0.0)
        self.pending = bool(self.stuck.any())

    def _decide(self, M: np.ndarray, tau_bar: np.ndarray) -> None:
        """Stick/slip of the resting joints C: the box problem of maximal dissipation.

        M q̈ = τ̄ + E_C λ with a_C = a₀ + A λ (A = (M⁻¹)_CC, a₀ = (M⁻¹τ̄)_C) and, per joint,
        |λ_i| ≤ f_c,i, a_i = 0 if |λ_i| < f_c,i, a_i λ_i ≤ 0 at the bound: λ minimises
        ½ λᵀAλ + a₀ᵀλ over the box (its KKT conditions), solved exactly when all stick, else by
        projected Gauss–Seidel. Joints at the bound with a_i ≠ 0 slip along a_i; the others stick.
        """
        self.pending = False
        C = np.flatnonzero(self.stuck)
        Minv = np.linalg.inv(M)
        a0 = (Minv @ tau_bar)[C]
        A = Minv[np.ix_(C, C)]
        f = self.fc[C]
        lam = -np.linalg.solve(A, a0)  # all held
        if np.all(np.abs(lam) <= f):
            return
        lam = np.clip(lam, -f, f)
        diag = np.diag(A).copy()
        for _ in range(1000):
            change = 0.0
            for i in range(C.size):
                new = min(max(lam[i] - (a0[i] + A[i] @ lam) / diag[i], -f[i]), f[i])
                change = max(change, abs(new - lam[i]))
                lam[i] = new
            if change <= 1e-14 * f.max():
                break
        a = a0 + A @ lam
        d = -np.sign(lam)
        slip = (np.abs(lam) >= f * (1.0 - 1e-9)) & (a * d > 0.0)
        for j, dj in zip(C[slip], d[slip], strict=True):
            self.stuck[j] = False
            self.s[j] = dj
            self.fs[j] = self.fc[j] * dj
            self.breakaways += 1

    # ------------------------------------------------------------------ forward dynamics
    def aba(self, model, data, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """q̈ of the plant with friction, for the input torque τ (a drop-in for ``pin.aba``)."""
        if not self.pending and not self.stuck.any():
            return pin.aba(model, data, q, v, tau - self.b * v - self.fs)
        M = _sym_crba(model, data, q)
        rhs = tau - pin.nonLinearEffects(model, data, q, v)
        return self.solve(M, rhs, v)

    def solve(self, M: np.ndarray, rhs: np.ndarray, v: np.ndarray) -> np.ndarray:
        """q̈ from M q̈ = rhs + τ_f (rhs = τ − h(q, q̇)), the resting joints held if they stick."""
        tau_bar = rhs - self.b * v - self.fs
        if self.pending:
            self._decide(M, tau_bar)
            tau_bar = rhs - self.b * v - self.fs
        if not self.stuck.any():
            return np.linalg.solve(M, tau_bar)
        a = np.zeros(self.n)
        F = np.flatnonzero(~self.stuck)
        if F.size:
            a[F] = np.linalg.solve(M[np.ix_(F, F)], tau_bar[F])
        return a

    # ------------------------------------------------------------------ the step
    def step(
        self,
        sim: Any,
        t: float,
        x: np.ndarray,
        k1: np.ndarray,
        k: int,
        h: float,
        refs: tuple | None = None,
        euler: bool = False,
    ) -> tuple[np.ndarray, list, Any]:
        """One ETDRK4 (or ETD1) step from (t, x) with the current mode; ``k1`` = ẋ at (t, x).

        Returns the new state (before stop events), the plant inputs of the later stages (for
        the no-input-power test) and the two mid-step stage states (for the dissipation
        quadrature; ``x`` itself for ETD1).
        """
        n = self.n
        modes = _Modes(n, _sym_crba(sim.model, sim.data, x[:n]), self.b, ~self.stuck, h)
        self.rho = modes.rho
        N1 = modes.nonlinear(x, k1)
        if euler:
            return modes.apply(0, h, x) + h * modes.apply(1, h, N1), [], x
        h2 = 0.5 * h
        if refs is not None:
            r2, r4 = refs
        else:
            r2, r4 = sim.reference(t + h2), sim.reference(t + h)
        stage = sim.stage
        E2x = modes.apply(0, h2, x)
        xa = E2x + h2 * modes.apply(1, h2, N1)
        fa, _, ua, *_ = stage(t + h2, xa, k, r2)
        Na = modes.nonlinear(xa, fa)
        xb = E2x + h2 * modes.apply(1, h2, Na)
        fb, _, ub, *_ = stage(t + h2, xb, k, r2)
        Nb = modes.nonlinear(xb, fb)
        xc = modes.combine(h2, [(0, 1.0, xa), (1, h2, 2.0 * Nb - N1)])
        fc, _, uc, *_ = stage(t + h, xc, k, r4)
        Nc = modes.nonlinear(xc, fc)
        x1 = modes.combine(
            h,
            [
                (0, 1.0, x),
                (1, h, N1),
                (2, h, 2.0 * (Na + Nb) - 3.0 * N1 - Nc),
                (3, h, 4.0 * (N1 - Na - Nb + Nc)),
            ],
        )
        return x1, [ua, ub, uc], (xa, xb)

    def finish(self, model, data, x: np.ndarray) -> np.ndarray:
        """Stop events of the step just taken (in place), then the mode of the next step."""
        n = self.n
        v = x[n : 2 * n]
        stop = self.coulomb & (self.s != 0.0) & (self.s * v <= 0.0)
        if stop.any():
            # the held joints stay held: the impulse acts on the stopping and the stuck joints
            Z = np.flatnonzero(stop | self.stuck)
            Minv = np.linalg.inv(_sym_crba(model, data, x[:n]))
            v -= Minv[:, Z] @ np.linalg.solve(Minv[np.ix_(Z, Z)], v[Z])
            v[Z] = 0.0
            self.stops += int(stop.sum())
        self.last = (self.s, self.fs, self.stuck)  # the mode of the step just taken
        self.start(v)
        return x

    def dissipation_rate(self, x: np.ndarray) -> float:
        """q̇ᵀ B q̇ + f_cᵀ (s∘q̇) with the last step's s (the power the friction takes out)."""
        v = x[self.n : 2 * self.n]
        return float(v @ (self.b * v) + self.last[1] @ v)

    def describe(self) -> dict:
        return {"damping": self.b.tolist(), "coulomb": self.fc.tolist()}


class TorqueSaturation:
    """τ clipped at the effort limits, wrapped around a law's ``calc``; counts when and how much.

    Joints without a finite positive limit are not clipped. Every evaluation of the law (each
    integrator stage) is counted: ``fraction`` is the share of evaluations at the limit.
    """

    def __init__(self, calc: Callable, limit: np.ndarray):
        self.inner = calc
        self.limit = np.where(np.isfinite(limit) & (limit > 0), limit, np.inf)
        n = len(limit)
        self.calls = 0
        self.count = np.zeros(n, dtype=np.int64)
        self.first_t = np.full(n, np.nan)
        self.last_t = np.full(n, np.nan)
        self.max_excess = np.zeros(n)

    def __call__(self, t, z, meas, ref):
        tau, zdot = self.inner(t, z, meas, ref)
        self.calls += 1
        excess = np.abs(tau) - self.limit
        over = excess > 0
        if over.any():
            self.count += over
            self.first_t[over & np.isnan(self.first_t)] = t
            self.last_t[over] = t
            np.maximum(self.max_excess, np.where(over, excess, 0.0), out=self.max_excess)
            tau = np.clip(tau, -self.limit, self.limit)
        return tau, zdot

    def summary(self) -> dict:
        """JSON-able record: limits, saturated fraction, first/last time, max excess per joint."""
        calls = max(self.calls, 1)

        def _l(a):
            return [None if not np.isfinite(x) else float(x) for x in a]

        return {
            "limit": _l(self.limit),
            "fraction": (self.count / calls).tolist(),
            "first_t": _l(self.first_t),
            "last_t": _l(self.last_t),
            "max_excess": self.max_excess.tolist(),
        }


class EnergyCheck:
    """A passive step (no input power) must not gain energy beyond its own integration error.

    Over the step, E₁ − E₀ + D ≤ tol, where D = ∫ (q̇ᵀBq̇ + f_cᵀ(s∘q̇)) dt is the friction's
    dissipation (Simpson's rule on the step's stages; 0 without friction) and

        tol = 10⁻¹² · (T + |V| + m g · 1 m) + 2 ε_h + |D_Simpson − D_trapezoid|
              + 10⁻⁶ · (T + |V| + m g · 1 m),

    the first term rounding at the energy's magnitude (T, V kinetic and potential energy, m the
    arm's mass), ε_h the step's energy error estimated by step doubling (|E(x_h) − E(x_h/2,h/2)|
    · 2ᵖ/(2ᵖ − 1), p the method's order; computed only when E₁ − E₀ + D exceeds the other two
    terms, the third being the uncertainty of the quadrature of D, 0 without friction; the last
    a floor below which a one-step gain is integration error, not divergence). The energy
    also may not grow in a step whose estimated error ε_h exceeds 10⁻⁴ of the energy scale: such a
    step is too coarse to tell integration error from a genuine gain.
    """

    rel_round = 1e-12
    coarse = 1e-4
    #: a gain below this fraction of the energy scale in one step is never a divergence: far from
    #: its asymptotic regime (a light wrist spinning at 300 rad/s, ω·h ≈ 0.3) step doubling
    #: underestimates RK4's error ~20× (kinova's free fall at 1 ms gains 7e-8 of its energy in
    #: one step, estimated 4e-9); a genuine instability gains orders of magnitude more
    floor = 1e-6

    def __init__(
        self, sim: Any, step: Callable, order: int, friction: JointFriction | _Viscous | None
    ):
        self.sim = sim
        self.step = step
        self.order = order
        self.friction = friction
        #: the friction whose stick/slip modes a step doubling must hold (None: no modes)
        self.modes = friction if isinstance(friction, JointFriction) else None
        self.doublings = 0
        self._mg: tuple[Any, float] = (None, 0.0)

    def _energies(self, x):
        sim = self.sim
        n = sim.n
        T = float(pin.computeKineticEnergy(sim.model, sim.data, x[:n], x[n : 2 * n]))
        V = float(pin.computePotentialEnergy(sim.model, sim.data, x[:n]))
        return T, V

    def __call__(self, t, h, k, x0, x1, x_mid) -> None:
        """Raise SimulationDiverged if the passive step (t, x0) → (t + h, x1) gained energy."""
        if self.rel_round == math.inf:  # switched off
            return
        T0, V0 = self._energies(x0)
        T1, V1 = self._energies(x1)
        E0, E1 = T0 + V0, T1 + V1
        D = dD = 0.0
        fr = self.friction
        if fr is not None:
            d0, d1 = fr.dissipation_rate(x0), fr.dissipation_rate(x1)
            trap = 0.5 * h * (d0 + d1)
            if x_mid is x0:
                D, dD = trap, 0.5 * h * abs(d1 - d0)
            else:
                # Simpson's rule on the two mid-step stages of ETDRK4; the uncertainty: the
                # trapezoid's difference and the spread of the two mid-step approximations
                da, db = fr.dissipation_rate(x_mid[0]), fr.dissipation_rate(x_mid[1])
                D = h / 6.0 * (d0 + 2.0 * (da + db) + d1)
                dD = abs(D - trap) + 2.0 * h / 3.0 * abs(da - db)
        sim = self.sim
        if self._mg[0] is not sim.model:  # (a payload change replaces the model)
            mass = float(np.sum([i.mass for i in sim.model.inertias]))
            self._mg = (sim.model, mass * float(np.linalg.norm(sim.model.gravity.linear)))
        mg = self._mg[1]
        scale = max(T0 + abs(V0), T1 + abs(V1)) + mg
        gain = E1 - E0 + D
        tol = self.rel_round * scale
        if gain <= tol + dD:  # within rounding and the dissipation quadrature's uncertainty
            return
        eps = self._error(t, h, k, x0, x1)
        where = (
            f"energy grew from {E0:.12g} to {E1:.12g} J (by {E1 - E0:.3e} J"
            + (f", {gain:.3e} J with the dissipation {D:.3e} J" if fr is not None else "")
            + ") in a step with no input power"
        )
        if gain > tol + 2.0 * eps + dD + self.floor * scale:
            raise SimulationDiverged(
                t + h, x1, f"{where}; the step's integration error is only ≈ {eps:.3e} J"
            )
        if eps > self.coarse * scale:
            raise SimulationDiverged(
                t + h,
                x1,
                f"{where}, and the step's integration error ≈ {eps:.3e} J exceeds "
                f"{self.coarse:g} of the energy scale {scale:.6g} J: the step is too large",
            )

    def _error(self, t, h, k, x0, x1) -> float:
        """Energy error of the step by step doubling (the mode of friction held)."""
        self.doublings += 1
        fr = self.modes
        saved = None
        if fr is not None:  # the step's own mode (finish() has set the next one)
            saved = (fr.s, fr.fs, fr.stuck, fr.pending)
            fr.s, fr.fs, fr.stuck = fr.last
            fr.pending = False
        try:
            sim = self.sim
            xh = self.step(sim, t, x0, k, h)
            xm = self.step(sim, t, x0, k, 0.5 * h)
            xm = self.step(sim, t + 0.5 * h, xm, k, 0.5 * h)
        finally:
            if fr is not None and saved is not None:
                fr.s, fr.fs, fr.stuck, fr.pending = saved
        Eh = sum(self._energies(xh))
        Em = sum(self._energies(xm))
        p = self.order
        return abs(Eh - Em) * 2.0**p / (2.0**p - 1.0)


def rk4_step(sim: Any, t: float, x: np.ndarray, k: int, h: float) -> np.ndarray:
    """One classical RK4 step of the closed loop (references evaluated at the stage times)."""
    stage = sim.stage
    h2 = 0.5 * h
    ref = sim.reference
    k1 = stage(t, x, k, ref(t))[0]
    k2 = stage(t + h2, x + h2 * k1, k, ref(t + h2))[0]
    k3 = stage(t + h2, x + h2 * k2, k, ref(t + h2))[0]
    k4 = stage(t + h, x + h * k3, k, ref(t + h))[0]
    return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def euler_step(sim: Any, t: float, x: np.ndarray, k: int, h: float) -> np.ndarray:
    return x + h * sim.stage(t, x, k, sim.reference(t))[0]


def friction_step(fr: JointFriction, euler: bool) -> Callable:
    """The plant step with friction as a ``step(t, x, k, h)`` callable (the mode held)."""

    def step(sim: Any, t: float, x: np.ndarray, k: int, h: float) -> np.ndarray:
        k1 = sim.stage(t, x, k, sim.reference(t))[0]
        return fr.step(sim, t, x, k1, k, h, None, euler)[0]

    return step


#: dt·λmax(M⁻¹B) up to which viscous damping is integrated by the plain RK4 stages: RK4's
#: stability interval on the negative real axis is 2.78; at 0.1 the damping's local error
#: (ρ⁵/120 of the damped mode) is far below the rigid part's
EXPLICIT_DAMPING_LIMIT = 0.1


def damping_stiffness(plant: Any, b: np.ndarray, dt: float, n_samples: int = 16) -> float:
    """dt · max λ(M(q)⁻¹ B) over the home posture and ``n_samples`` seeded postures."""
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(plant.lower), plant.lower, -np.pi)
    hi = np.where(np.isfinite(plant.upper), plant.upper, np.pi)
    postures = [plant.q_home] + [rng.uniform(lo, hi) for _ in range(n_samples)]
    sb = np.sqrt(b)
    worst = 0.0
    for q in postures:
        Minv = np.linalg.inv(plant.M(q))
        worst = max(worst, float(np.linalg.eigvalsh(sb[:, None] * Minv * sb[None, :])[-1]))
    return dt * worst


class _Viscous:
    """The dissipation rate q̇ᵀBq̇ of viscous-only damping (for the energy check)."""

    def __init__(self, b: np.ndarray):
        self.b = b
        self.n = len(b)

    def dissipation_rate(self, x: np.ndarray) -> float:
        v = x[self.n : 2 * self.n]
        return float(v @ (self.b * v))


def attach(
    sim: Any,
    plant: Any,
    controller: Any,
    *,
    friction: bool,
    torque_limits: bool,
    method: str,
    rel_round: float,
    dt: float,
) -> dict:
    """Wire the plant's friction, saturation and energy check into the simulator's loop ``sim``.

    Viscous damping without Coulomb friction whose stiffness dt·λmax(M⁻¹B) is at most
    :data:`EXPLICIT_DAMPING_LIMIT` (the Panda's 0.003 N·m·s) enters the plain RK4 stages; stiff
    damping (z1, xarm7) or any Coulomb friction takes the ETDRK4 / stick-slip step.

    Sets ``sim.plant_acceleration`` (the plant's forward dynamics, with friction), ``sim.calc``
    (the law, saturated), ``sim.friction`` (None for an ideal plant), ``sim.saturation`` and
    ``sim.monitor.energy_check``; returns the ``meta["plant"]`` record.

    Raises
    ------
    ConfigError
        ``solve_ivp`` with plant friction (stiction needs the fixed-step stick/slip decision), or
        effort limits with an acceleration-feedback law (τ is solved with q̈; a clip breaks it).
    """
    fr = JointFriction(plant) if friction else None
    if fr is not None and not fr.active:
        fr = None
    if fr is not None and method == "solve_ivp":
        raise ConfigError(
            f"{plant.name} has joint damping/friction: method='solve_ivp' cannot integrate its "
            "stiction; use method='rk4' or 'euler' (the fixed-step stick/slip decision), or "
            "friction=False"
        )
    sat = None
    if torque_limits:
        if "a" in controller.measures:
            raise ConfigError(
                f"{controller.id} feeds back the acceleration: torque_limits is not supported "
                "with it (τ and q̈ are solved together; a clip would break the loop)"
            )
        sat = TorqueSaturation(sim.calc, np.asarray(plant.effort_limit, dtype=float))
        sim.calc = sat
    # the damping's integration: plain RK4 stages for light viscous damping without Coulomb
    # friction (far inside RK4's stability region, 4th order like the rigid part), else the
    # ETDRK4 / stick-slip step
    rho = None
    if fr is not None and not np.any(fr.coulomb) and method != "euler":
        rho = damping_stiffness(plant, fr.b, dt)
        if rho > EXPLICIT_DAMPING_LIMIT:
            rho = None
    dissipation: JointFriction | _Viscous | None = fr
    if fr is not None and rho is not None:
        b = fr.b
        aba = pin.aba

        def damped_acceleration(q, v, u):
            return aba(sim.model, sim.data, q, v, u - b * v)

        damped_acceleration.damping = b  # type: ignore[attr-defined]  # the compiled loop's u − b v
        sim.plant_acceleration = damped_acceleration
        step, order, dissipation = rk4_step, 4, _Viscous(b)
        scheme = f"explicit RK4 (dt·λmax(M⁻¹B) = {rho:.3g})"
    elif fr is not None:
        fr_aba = fr.aba

        def plant_acceleration(q, v, u):
            return fr_aba(sim.model, sim.data, q, v, u)

        sim.plant_acceleration = plant_acceleration
        sim.friction = fr
        step, order = friction_step(fr, method == "euler"), (1 if method == "euler" else 4)
        scheme = "ETDRK4 (exact in the damping)"
    else:
        step, order = (euler_step, 1) if method == "euler" else (rk4_step, 4)
    check = EnergyCheck(sim, step, order, dissipation)
    check.rel_round = rel_round
    sim.monitor.energy_check = check
    sim.saturation = sat
    return {
        "friction": fr is not None,
        **(fr.describe() if fr is not None else {}),
        **({"damping_scheme": scheme} if fr is not None else {}),
        "torque_limits": None if sat is None else sat.summary()["limit"],
    }
