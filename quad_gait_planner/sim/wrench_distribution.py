"""How a wrench on the robot spreads over its ground contacts: the contact forces that the
inverse-dynamics feed-forward asks the stance feet to carry.

Pure planar geometry, no robot model: points [m] and forces [N] in world axes (z up, flat
ground at ``ground_height``), moments [N m] about a given origin.
"""

from __future__ import annotations

import math
from typing import Sequence

LOAD_FLOOR = 0.1
"""[-] The share of the vertical load each of four stance feet is given at least, where the
centre of pressure allows it: the lightest stance foot is the first that model error or a push
releases (``docs/performance.md``, robustness)."""


def _barycentric(
    a: Sequence[float], b: Sequence[float], c: Sequence[float], p: Sequence[float]
) -> tuple[float, float, float]:
    """Barycentric coordinates of p in the triangle (a, b, c) (2D points)."""
    abx, aby, acx, acy = b[0] - a[0], b[1] - a[1], c[0] - a[0], c[1] - a[1]
    apx, apy = p[0] - a[0], p[1] - a[1]
    det = abx * acy - acx * aby
    wb = (apx * acy - acx * apy) / det
    wc = (abx * apy - apx * aby) / det
    return 1.0 - wb - wc, wb, wc


def _triangle_det(a: Sequence[float], b: Sequence[float], c: Sequence[float]) -> float:
    """Twice the signed area [m^2] of the triangle (a, b, c) (2D points)."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])


def support_weights(
    points: Sequence[Sequence[float]], target: Sequence[float], floor: float = LOAD_FLOOR
) -> list[float]:
    """Weights w_i >= 0 summing to 1 with sum w_i points_i = target: how a vertical load whose
    centre of pressure is ``target`` (x, y) [m] spreads over ground points (n x 2, n <= 4).

    Three points: the barycentric coordinates.  Four (a one-parameter family): the smallest
    (2-norm) weights, moved along the family just enough to give every point at least
    ``floor`` of the load (a stance foot kept lightly loaded is not released by the smallest
    disturbance), or if the target does not allow that, the weights whose smallest entry is
    largest.  Two: the target projected onto the segment; one: 1.  A target outside the
    points' hull gets the nearest weights clipped to >= 0: the load cannot be carried as asked.
    """
    n = len(points)
    if n == 1:
        return [1.0]
    if n == 2:
        (ax, ay), (bx, by) = points[0][:2], points[1][:2]
        ex, ey = bx - ax, by - ay
        length = ex * ex + ey * ey
        t = 0.0 if length <= 0.0 else ((target[0] - ax) * ex + (target[1] - ay) * ey) / length
        t = min(1.0, max(0.0, t))
        return [1.0 - t, t]
    if n == 3:
        if abs(_triangle_det(*points)) < 1e-12:
            weights = [1.0 / 3.0] * 3
        else:
            weights = list(_barycentric(points[0], points[1], points[2], target))
    else:
        # A particular solution in the best-conditioned triangle (weight 0 on the fourth
        # point k) plus s times the family's direction: the fourth point's own barycentric
        # coordinates with -1 at k (sum beta_i p_i - p_k = 0, sum beta_i - 1 = 0).
        triangles = [[i for i in range(4) if i != k] for k in range(4)]
        dets = [abs(_triangle_det(*(points[i] for i in t))) for t in triangles]
        k = max(range(4), key=dets.__getitem__)
        if dets[k] < 1e-12:
            return [0.25] * 4
        i, j, h = triangles[k]
        base = [0.0] * 4
        base[i], base[j], base[h] = _barycentric(points[i], points[j], points[h], target)
        direction = [0.0] * 4
        direction[i], direction[j], direction[h] = _barycentric(
            points[i], points[j], points[h], points[k]
        )
        direction[k] = -1.0
        # min over i of w_i(s) is concave and piecewise linear: its maximum is at a crossing
        # of a rising and a falling w_i (or the family has no falling entry, which -1 rules out).
        best_s, best = 0.0, -math.inf
        for r in range(4):
            if direction[r] <= 0.0:
                continue
            for f in range(4):
                if direction[f] >= 0.0:
                    continue
                s = (base[f] - base[r]) / (direction[r] - direction[f])
                value = min(base[m] + s * direction[m] for m in range(4))
                if value > best:
                    best_s, best = s, value
        if best <= floor:
            s = best_s
        else:
            low, high = -math.inf, math.inf
            for m in range(4):
                if direction[m] > 0.0:
                    low = max(low, (floor - base[m]) / direction[m])
                elif direction[m] < 0.0:
                    high = min(high, (floor - base[m]) / direction[m])
            norm = sum(d * d for d in direction)
            s = min(max(-sum(b * d for b, d in zip(base, direction)) / norm, low), high)
        weights = [base[m] + s * direction[m] for m in range(4)]
    if min(weights) < 0.0:
        weights = [max(w, 0.0) for w in weights]
        total = sum(weights)
        weights = [w / total for w in weights]
    return weights


def distribute_wrench(
    force: Sequence[float],
    moment: Sequence[float],
    origin: Sequence[float],
    points: Sequence[Sequence[float]],
    ground_height: float = 0.0,
    floor: float = LOAD_FLOOR,
) -> list[list[float]]:
    """Contact forces f_i [N] (n x 3, world) at ``points`` (n x 3) [m] with sum f_i = ``force``
    [N] and sum (p_i - origin) x f_i = ``moment`` [N m] (world axes, about ``origin``).

    The wrench is put through its centre of pressure on the ground (the point about which it
    has no horizontal moment); ``support_weights`` (with ``floor``) splits it over the feet,
    every foot taking the same share of the tangential force as of the normal one, so all
    feet use the same friction ratio |F_t| / F_z, the smallest that can carry the wrench.
    The remaining moment m_z about the vertical is added as tangential forces in proportion to
    each foot's load, f_i += w_i m_z z x (p_i - c) / sum w_j |p_j - c|^2 about the loads' centre
    c = sum w_j p_j (their sum is zero; the least-norm forces weighted by 1 / w_i).
    With no upward force to spread (the robot does not press on the ground) the force is
    split evenly and the moment is not balanced.
    """
    fx, fy, fz = force
    mx, my, mz = moment
    ox, oy, oz = origin
    n = len(points)
    if fz <= 1e-9 * (abs(fx) + abs(fy) + 1.0):
        return [[fx / n, fy / n, fz / n] for _ in range(n)]
    lever_z = oz - ground_height
    target = (ox - (my + lever_z * fx) / fz, oy - (lever_z * fy - mx) / fz)
    weights = support_weights([p[:2] for p in points], target, floor)
    forces = [[w * fx, w * fy, w * fz] for w in weights]
    cx = sum(w * p[0] for w, p in zip(weights, points))
    cy = sum(w * p[1] for w, p in zip(weights, points))
    yaw_residual = mz - ((cx - ox) * fy - (cy - oy) * fx)
    # The moment about the vertical: foot i adds w_i rate z x (p_i - c) about the loads' centre
    # c, so what it adds to a foot's friction ratio depends on its lever, not on how lightly it
    # is loaded; where the loads give no lever (one loaded foot), the feet share it evenly.
    spread = sum(w * ((p[0] - cx) ** 2 + (p[1] - cy) ** 2) for w, p in zip(weights, points))
    shares = weights
    if n >= 2 and spread <= 1e-12:
        cx, cy = sum(p[0] for p in points) / n, sum(p[1] for p in points) / n
        spread = sum((p[0] - cx) ** 2 + (p[1] - cy) ** 2 for p in points)
        shares = [1.0] * n
    if n >= 2 and spread > 0.0:
        rate = yaw_residual / spread
        for f, p, share in zip(forces, points, shares):
            f[0] -= rate * share * (p[1] - cy)
            f[1] += rate * share * (p[0] - cx)
    return forces
