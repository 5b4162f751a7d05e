"""The liquid's energy budget: the work each force does on it, step by step.

How a physics defect is found (PHYSICS.md, "Energy budget"; Violeau 2012, "Fluid Mechanics
and the SPH Method", ch. 3; Monaghan 2005, Rep. Prog. Phys. 68:1703). The mechanical energy
of the liquid is E = sum_i m_i (|v_i|^2 / 2 - g . x_i) [J]. Over one step the velocity of a
particle changes by the increments of the forces, dv = sum_F dv_F, and its position by
dt v (the velocity that moves it) plus what the safety net does. With the mid-step velocity
vbar = (v^n + v^{n+1}) / 2, sum_F m dv_F . vbar is exactly the change of the kinetic energy,
so the work of each force,

    W_F = sum_i m_i dv_F,i . vbar_i,

adds up, with the gravity terms below, to the change of E to rounding (``closure``). Gravity
is conservative, but the semi-implicit Euler step moves a particle with v^{n+1}, not vbar:
what that leaves, sum_i m_i dt g . (vbar_i - v_i^{n+1}), is the ``integration`` term (O(dt^2)
per step; it vanishes at rest). XSPH moves particles with a smoothed velocity: the potential
energy that changes is ``xsph``. The safety net changes positions and velocities: its term is
the energy it changes. Particles that the pours add, that their guides steer and that leave
the domain are ``inflow`` and ``removal`` (the simulation records those).

Terms [J], per step: ``pressure`` and ``wall_pressure`` (the pressure between liquid particles
and that of the walls; DFSPH: the constant-density solve), ``divergence`` and
``wall_divergence`` (DFSPH's divergence-free solve), ``viscosity``, ``wall_friction`` (with
the contact line's), ``surface_tension`` (cohesion, curvature and adhesion; the classic
solver's colour-field force), ``buoyancy`` (the classic solver's Kelager term), ``integration``,
``xsph``, ``safety_net``, ``inflow``, ``removal``.

Without inflow E may only fall: viscosity and friction only take energy out; pressure in an
incompressible liquid does no net work; walls at rest do none on liquid at rest.

Recording costs a few extra passes per step (the viscosity, wall friction and surface
tension are evaluated apart), so it is off unless a budget is attached to a solver
(``Solver.budget``, ``Simulation.attach_budget``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

TERMS = (
    "pressure",
    "wall_pressure",
    "divergence",
    "wall_divergence",
    "viscosity",
    "wall_friction",
    "surface_tension",
    "buoyancy",
    "integration",
    "xsph",
    "safety_net",
    "inflow",
    "removal",
)


def mechanical_energy(m: np.ndarray, x: np.ndarray, v: np.ndarray, gravity) -> float:
    """E = sum_i m_i (|v_i|^2 / 2 - g . x_i) [J]: masses [kg] (n,), positions [m] and
    velocities [m/s] (n, 3), gravity [m/s^2] (3,). The zero of the potential is y = 0."""
    g = np.asarray(gravity, dtype=np.float64)
    return float(np.dot(m, 0.5 * np.einsum("ij,ij->i", v, v) - x @ g))


@dataclass
class StepBudget:
    """The budget of one step: time [s] at its end, dt [s], E [J] at its end, the work of each
    term [J] and how far the terms miss the change of E [J] (rounding only)."""

    time: float
    dt: float
    energy: float
    work: dict[str, float]
    closure: float


@dataclass
class EnergyBudget:
    """Records the work of each force on the liquid (see the module docstring).

    A solver step calls ``begin`` with the state, then ``velocity_change`` for every
    increment of the velocities it applies and ``moved`` when it moves the particles;
    ``end`` closes the step. ``steps`` keeps a ``StepBudget`` per step; ``totals`` the work
    of each term over the run [J]; with ``per_particle``, ``by_id[term]`` the work each
    particle received over the run [J], indexed by its id (where the liquid gains energy)."""

    gravity: np.ndarray
    steps: list[StepBudget] = field(default_factory=list)
    totals: dict[str, float] = field(default_factory=lambda: dict.fromkeys(TERMS, 0.0))
    keep_steps: bool = True
    time: float = 0.0  # s, advanced by each step's dt
    per_particle: bool = False  # also book each particle's share, by particle id (``by_id``)

    def __post_init__(self):
        self.gravity = np.asarray(self.gravity, dtype=np.float64)
        self._open = False
        self.by_id: dict[str, np.ndarray] = {}

    # -- a solver step ----------------------------------------------------------------------
    def begin(self, state) -> None:
        """Start of a solver step: remembers v^n, x^n and E^n."""
        self._m = state["mass"].copy()
        self._ids = state["id"].copy() if self.per_particle else None
        self._x0 = state["x"].copy()
        self._v0 = state["v"].copy()
        self._e0 = mechanical_energy(self._m, self._x0, self._v0, self.gravity)
        self._dv: dict[str, np.ndarray] = {}
        self._dt = 0.0
        self._open = True

    def velocity_change(self, name: str, dv: np.ndarray) -> None:
        """A force's velocity increment dv [m/s] (n, 3) in this step (added to earlier ones of
        the same name)."""
        if name in self._dv:
            self._dv[name] = self._dv[name] + dv
        else:
            self._dv[name] = np.array(dv, dtype=np.float64)

    def pressure_change(self, name: str, dv: np.ndarray, wall_dv: np.ndarray) -> None:
        """A pressure solve's total increment dv [m/s] (n, 3), of which wall_dv is the walls'
        part: recorded as ``name`` (between liquid particles) and ``wall_<name>``."""
        self.velocity_change(name, dv - wall_dv)
        self.velocity_change("wall_" + name, wall_dv)

    def moved(self, dt: float, x_moved, v_before_net) -> None:
        """The position update of the step: particles moved from where ``begin`` found them to
        x_moved [m] (n, 3) in dt [s] while their velocity was v_before_net [m/s] (n, 3) (XSPH
        moves them with another); the safety net acts on the state after this call."""
        self._dt = dt
        self._x_moved = np.array(x_moved, dtype=np.float64)
        self._v_before_net = np.array(v_before_net, dtype=np.float64)

    def end(self, state) -> StepBudget:
        """End of the solver step: the work of each term, from the state after it."""
        if not self._open:
            raise RuntimeError("EnergyBudget.end without begin")
        self._open = False
        m, g, dt = self._m, self.gravity, self._dt
        x1, v1 = state["x"], state["v"]
        vbar = 0.5 * (self._v0 + v1)
        parts = {name: np.einsum("ij,ij->i", dv, vbar) for name, dv in self._dv.items()}
        net = np.einsum("ij,ij->i", v1 - self._v_before_net, vbar) - (x1 - self._x_moved) @ g
        parts["safety_net"] = net
        # Gravity's increment dt g is no term: it balances the potential energy of the move,
        # up to what moving with v^{n+1} instead of vbar leaves (semi-implicit Euler).
        parts["integration"] = dt * ((vbar - self._v_before_net) @ g)
        parts["xsph"] = -((self._x_moved - self._x0 - dt * self._v_before_net) @ g)
        work = dict.fromkeys(TERMS, 0.0)
        for name, per in parts.items():
            work[name] += float(np.dot(m, per))
            if self.per_particle:
                self._book(name, m * per)
        e1 = mechanical_energy(m, x1, v1, g)
        closure = (e1 - self._e0) - sum(work.values())
        self.time += dt
        step = StepBudget(time=self.time, dt=dt, energy=e1, work=work, closure=closure)
        for name, value in work.items():
            self.totals[name] += value
        if self.keep_steps:
            self.steps.append(step)
        return step

    def _book(self, name: str, values: np.ndarray) -> None:
        ids = self._ids
        top = int(ids.max(initial=-1)) + 1
        arr = self.by_id.get(name)
        if arr is None or len(arr) < top:
            grown = np.zeros(max(top, 2 * len(arr) if arr is not None else top))
            if arr is not None:
                grown[: len(arr)] = arr
            arr = self.by_id[name] = grown
        arr[ids] += values  # ids are unique

    # -- outside the solver step ------------------------------------------------------------
    def outside(self, name: str, before: float, after: float) -> None:
        """Energy [J] that the simulation adds or takes outside the solver's step (``inflow``:
        particles a pour adds and the guides that steer them; ``removal``: particles that
        leave the domain): E after minus E before."""
        self.totals[name] += after - before
        if self.keep_steps and self.steps:
            self.steps[-1].work[name] += after - before
            self.steps[-1].energy += after - before


def releasable_energy(m: np.ndarray, x: np.ndarray, gravity, floor: float) -> float:
    """sum_i m_i |g| (h_i - floor) [J]: the potential energy the liquid (masses [kg] (n,),
    positions [m] (n, 3)) could release falling to the height floor [m] along gravity [m/s^2]
    (3,); the scale the budget's tolerances are stated in."""
    g = np.asarray(gravity, dtype=np.float64)
    gn = float(np.linalg.norm(g))
    if gn == 0.0:
        return 0.0
    height = -(x @ g) / gn
    return float(np.dot(m, gn * (height - floor)))
