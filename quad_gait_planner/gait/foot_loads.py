"""How the ZMP shares a robot's weight over its stance feet on flat ground (point contacts).

The stance feet's normal forces f_i carry the vertical force F_z and put its centre of pressure
at the ZMP z: sum f_i = F_z and sum f_i p_i = F_z z, so the load shares w_i = f_i / F_z are
non-negative weights with sum w_i = 1 and sum w_i p_i = z.  With three feet down they are z's
barycentric coordinates (unique); with four, any such weights.  "Every stance foot carries at
least a share rho" (w_i >= rho) is then a ZMP condition on a shrunk support polygon: with
w_i = rho + (1 - n rho) u_i (u in the simplex), z lies in rho sum p_i + (1 - n rho) conv(p),
the support polygon shrunk about its feet's centroid c by 1 - n rho.  Edge by edge: z is at
least n rho d_c inside the edge, where d_c is the centroid's distance inside it (a triangle's
edge moves in by rho times its height).  So the largest share every foot can be given is

    rho*(z) = min over edges of dist(z, edge) / (n d_c(edge)),

which ``largest_min_share`` computes; ``test/test_foot_loads.py`` checks it against a linear
program over the forces at every re-check sample of the shipped robots' plans.

Friction: a distribution with the same ratio |f_t| / f_n at every foot (f_i = w_i F, F the
contact wrench's force) needs no more than the total ratio |F_xy| / F_z, and no foot can need
less than that on average; so the total tangential force against mu F_z is the friction
condition (the ``friction`` family of ``planning/constraints.py``; the contact wrench's moment
about the vertical is left to tangential forces in proportion to the feet's loads, as the
plant's feed-forward does).
"""

from __future__ import annotations

import numpy as np

from .support_polygon import SupportPolygon


def required_distances(
    feet_xy: np.ndarray, share: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(normals (k, 2), offsets (k,), required (k,) [m]) of the support polygon of the stance
    feet ``feet_xy`` (n x 2, n >= 3) [m]: the ZMP keeps every foot's share at least ``share``
    [-] exactly when it is at least required[i] = n share d_c[i] inside edge i."""
    feet_xy = np.asarray(feet_xy, dtype=float)
    normals, offsets = SupportPolygon.from_points(feet_xy).edge_halfplanes()
    centroid = feet_xy.mean(axis=0)
    inside = normals @ centroid - offsets
    return normals, offsets, len(feet_xy) * share * inside


def largest_min_share(feet_xy: np.ndarray, zmp: np.ndarray) -> np.ndarray:
    """The largest share [-] of the vertical force that every stance foot (``feet_xy``, n x 2,
    n >= 3) can carry with the centre of pressure at each ZMP (m x 2 or 2,): rho*(z) above
    (negative outside the polygon: no distribution then)."""
    feet_xy = np.asarray(feet_xy, dtype=float)
    normals, offsets, per_share = required_distances(feet_xy, 1.0)
    points = np.atleast_2d(np.asarray(zmp, dtype=float))
    shares = np.min((points @ normals.T - offsets) / per_share, axis=1)
    return shares if np.ndim(zmp) == 2 else shares[0]
