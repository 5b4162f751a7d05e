"""Is a particle lattice at rest under pressure stable, for a smoothing kernel? (issue 16)

Run: python benchmarks/lattice_stability.py [--support S] [--grid N]

Under a uniform pressure p the symmetric SPH pressure force on particle i is
-(2 p m^2 / rho^2) sum_j grad_i W_ij, the gradient of the potential U = (2 p m^2 / rho^2)
sum_{pairs} W(r_ij). DFSPH's pressure is the Lagrange multiplier of the density constraint,
so at rest U's Hessian, on the displacements that leave every density unchanged to first
order, is the stiffness of the arrangement (Morris 1996, "A study of the stability properties
of smooth particle hydrodynamics", PASA 13; Dehnen & Aly 2012, MNRAS 425, 1068, section 4).
For a lattice a displacement wave u_j = e exp(i k . r_j) diagonalises it: the 3 x 3 matrix

    D(k) = sum_j (1 - cos k . r_j) Hess W(r_j),   Hess W = W'' u u^T + (W' / r) (I - u u^T)

with the density change of the wave proportional to c(k) = sum_j sin(k . r_j) grad W(r_j).
The modes orthogonal to c(k) move particles without changing any density: the constraint
cannot hold them, only D(k) can. A negative eigenvalue there is a mode that grows under
pressure: the lattice topples out of itself and the liquid stirs (the still tank).

Printed for each kernel (the cubic spline of the DFSPH and WCSPH solvers, SPlisHSPlasH's
default; Wendland C2, its other choice) and each lattice (simple cubic, as the scenes fill;
body- and face-centred at the same number density): the neighbours within the support, the
lowest eigenvalue of D(k) on the density-keeping modes over a grid of k in the Brillouin
cube, in units of |W''(0)| of that kernel, and where it lies. Positive: stable. Seconds.

What it showed (issue 16): the cubic spline's simple cubic lattice is unstable, by its
zig-zag mode k = (pi, pi, 0) / spacing at -0.14 |W''(0)|. That is the still tank's
toppling: with mirror walls and the pressure solved to 1e-5 it stays at 0.2-0.8 mm/s for
0.1 s, then runs at 25-28 mm/s while its energy falls (README, "What the energy budget
shows"). Wendland C2's lattice is stable, and the same tank then stays at 3-4 mm/s to 3 s;
but a stable arrangement under pressure also resists a slow flow, so Wendland C2 alone is no
remedy (the README gives the figures).
"""

from __future__ import annotations

import argparse
import math

import numpy as np


def wendland_d1(r: np.ndarray, h: float) -> np.ndarray:
    """W'(r) of Wendland C2, W = 21 / (2 pi h^3) (1 - q)^4 (1 + 4 q), q = r / h [1/m^4]."""
    q = r / h
    a = np.clip(1.0 - q, 0.0, None)
    return -210.0 / (math.pi * h**4) * q * a**3


def wendland_d2(r: np.ndarray, h: float) -> np.ndarray:
    """W''(r) of Wendland C2 [1/m^5]."""
    q = r / h
    a = np.clip(1.0 - q, 0.0, None)
    return 21.0 / (2.0 * math.pi * h**3) * (-20.0 * a**3 + 60.0 * q * a * a) / h**2


def cubic_d1(r: np.ndarray, h: float) -> np.ndarray:
    """W'(r) of the cubic spline with support h (k = 8 / (pi h^3), as smoothing.py and
    SPlisHSPlasH write it) [1/m^4]."""
    q = r / h
    k = 8.0 / (math.pi * h**3)
    outer = np.where(q <= 1.0, -6.0 * k * (1.0 - q) ** 2 / h, 0.0)
    return np.where(q <= 0.5, k * (18.0 * q * q - 12.0 * q) / h, outer)


def cubic_d2(r: np.ndarray, h: float) -> np.ndarray:
    """W''(r) of the cubic spline [1/m^5]."""
    q = r / h
    k = 8.0 / (math.pi * h**3)
    outer = np.where(q <= 1.0, 12.0 * k * (1.0 - q) / h**2, 0.0)
    return np.where(q <= 0.5, k * (36.0 * q - 12.0) / h**2, outer)


KERNELS = {
    "cubic_spline": (cubic_d1, cubic_d2),
    "wendland_c2": (wendland_d1, wendland_d2),
}


def lattice(kind: str, reach: int = 4) -> np.ndarray:
    """Lattice vectors (k, 3) of unit number density (spacing 1 for simple cubic), origin left
    out: "sc", "bcc" or "fcc"."""
    g = np.arange(-reach, reach + 1)
    cells = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3).astype(float)
    if kind == "sc":
        points = cells
    elif kind == "bcc":
        points = np.vstack([cells, cells + 0.5]) * 2 ** (1 / 3)
    elif kind == "fcc":
        basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
        points = (cells[:, None, :] + basis[None]).reshape(-1, 3) * 4 ** (1 / 3)
    else:
        raise ValueError(f"unknown lattice {kind!r}")
    return points[np.linalg.norm(points, axis=1) > 1e-9]


def lowest_density_free_mode(kernel: str, kind: str, support: float = 2.0,
                             grid: int = 13) -> tuple[float, np.ndarray, int]:  # fmt: skip
    """(lowest eigenvalue of D(k) on the density-keeping modes / |W''(0)|, its k / pi, the
    neighbours within the support) for the kernel with support ``support`` spacings."""
    d1, d2 = KERNELS[kernel]
    r_vec = lattice(kind)
    r = np.linalg.norm(r_vec, axis=1)
    inside = r < support
    r_vec, r = r_vec[inside], r[inside]
    u = r_vec / r[:, None]
    w1, w2 = d1(r, support), d2(r, support)
    hess = (w2 - w1 / r)[:, None, None] * u[:, :, None] * u[:, None, :]
    hess += (w1 / r)[:, None, None] * np.eye(3)
    grad = w1[:, None] * u
    scale = abs(float(d2(np.array([0.0]), support)[0]))
    best, where = math.inf, np.zeros(3)
    axis = np.linspace(-math.pi, math.pi, grid)
    for k in np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3):
        if not k.any():
            continue
        phase = r_vec @ k
        d = ((1.0 - np.cos(phase))[:, None, None] * hess).sum(axis=0)
        c = (np.sin(phase)[:, None] * grad).sum(axis=0)
        if np.linalg.norm(c) > 1e-9 * np.abs(d).max():
            # Density-keeping modes: the plane orthogonal to c (its two eigenvalues).
            basis = np.linalg.svd(c[None, :])[2][1:]
            lowest = float(np.linalg.eigvalsh(basis @ d @ basis.T)[0])
        else:
            lowest = float(np.linalg.eigvalsh(d)[0])
        if lowest < best:
            best, where = lowest, k / math.pi
    return best / scale, where, int(inside.sum())


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--support", type=float, default=2.0, help="kernel support in spacings")
    ap.add_argument("--grid", type=int, default=13, help="k points per axis")
    args = ap.parse_args(argv)
    print(f"support {args.support:g} spacings, {args.grid}^3 wave vectors")
    print(
        "| kernel | lattice | neighbours | lowest density-keeping mode / abs(W''(0)) | at k / pi |"
    )
    print("|---|---|---|---|---|")
    for kernel in KERNELS:
        for kind in ("sc", "bcc", "fcc"):
            value, k, n = lowest_density_free_mode(kernel, kind, args.support, args.grid)
            verdict = "stable" if value > 0 else "unstable"
            print(f"| {kernel} | {kind} | {n} | {value:+.4f} ({verdict}) | {np.round(k, 2)} |")


if __name__ == "__main__":
    main()
