"""Layers in a latte: the vertical profile of the espresso fraction and the temperature in a
run of a milk-and-espresso scene (examples/layered_latte.toml), and how many layers it shows.

    python benchmarks/latte_layers.py RUN_DIR [--liquid espresso] [--frames 0,30,-1]

Prints, for each chosen frame, the mean espresso fraction, temperature and particle count per
height band one particle spacing thick (liquid within 80 % of the cup's radius, so the wall's
boundary layer does not blur the profile), then the layers found: runs of bands whose fraction
stays within a step of its neighbours, separated by interfaces where the fraction changes by
more than STEP between adjacent bands. Xue et al. (2017, Nature Communications 8, 1960) see
several horizontal layers form over minutes as a stratified latte cools through its side wall.
"""

from __future__ import annotations

import argparse

import numpy as np

from coffeesim.runfolder import open_cache

STEP = 0.08
"""Change of the espresso fraction between adjacent bands that counts as an interface."""


def profile(frame, fraction: str, spacing: float, axis_radius: float):
    """(band centres [m], mean fraction, mean temperature [°C] or NaN, count) per band."""
    x = frame.positions
    keep = np.hypot(x[:, 0], x[:, 2]) < axis_radius
    y = x[keep, 1]
    c = frame.extra[fraction][keep]
    t = frame.extra.get("temperature")
    t = t[keep] if t is not None else np.full(len(y), np.nan)
    edges = np.arange(y.min(), y.max() + spacing, spacing) if len(y) else np.zeros(1)
    band = np.clip(np.digitize(y, edges) - 1, 0, max(len(edges) - 2, 0))
    out = []
    for b in range(len(edges) - 1):
        sel = band == b
        if sel.sum() >= 3:
            out.append((0.5 * (edges[b] + edges[b + 1]), c[sel].mean(), t[sel].mean(), sel.sum()))
    return out


def layers(rows) -> list[tuple[float, float, float]]:
    """(bottom [m], top [m], mean fraction) of each run of bands between interfaces, in the
    bulk: bands holding at least half the median band's particles (not the stream above the
    surface, nor the sparse band at the floor)."""
    if not rows:
        return []
    full = 0.5 * float(np.median([r[3] for r in rows]))
    rows = [r for r in rows if r[3] >= full]
    found, start = [], 0
    for k in range(1, len(rows) + 1):
        if k == len(rows) or abs(rows[k][1] - rows[k - 1][1]) > STEP:
            part = rows[start:k]
            found.append((part[0][0], part[-1][0], float(np.mean([r[1] for r in part]))))
            start = k
    return found


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--liquid", default="espresso", help="the poured liquid's preset name")
    ap.add_argument("--frames", default="0,-1", help="comma-separated frame indices")
    args = ap.parse_args()
    cache = open_cache(args.run_dir)
    spacing = cache.spacing
    objects = {o.name: o for o in cache.objects()}
    cup = objects.get("cup")
    radius = 0.8 * (0.5 * np.ptp(cup.vertices[:, 0]) if cup is not None else 1.0)
    fraction = f"fraction_{args.liquid.replace('-', '_')}"
    for index in (int(v) for v in args.frames.split(",")):
        frame = cache[index]
        if fraction not in frame.extra:
            raise SystemExit(f"{args.run_dir}: frame {frame.index} has no {fraction}")
        rows = profile(frame, fraction, spacing, radius)
        print(f"\nframe {frame.index}, t = {frame.time:.2f} s ({frame.count} particles)")
        print(f"{'height mm':>10} {args.liquid:>9} {'T °C':>7} {'count':>6}")
        for y, c, t, n in reversed(rows):
            print(f"{1e3 * y:10.1f} {c:9.3f} {t:7.2f} {n:6d}")
        found = layers(rows)
        print(f"{len(found)} layer(s) (interface: fraction step > {STEP} between bands):")
        for lo, hi, c in reversed(found):
            print(f"  {1e3 * lo:6.1f}-{1e3 * hi:6.1f} mm  {args.liquid} {c:.2f}")


if __name__ == "__main__":
    main()
