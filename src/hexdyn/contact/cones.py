"""Linearized friction cones: the pyramids ``G f <= h`` of k contacts and a projection into them.

Facet j of contact i is ``d_ij . f_i <= mu_eff (n_i . f_i)`` with ``d_ij`` the unit tangent at
angle ``2 pi j / n_facets`` from ``t1`` in the contact's tangent plane; then
``-n_i . f_i <= -f_min`` (when ``f_min > 0``) and ``n_i . f_i <= f_max`` (when finite).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hexdyn.contact.checks import vectors
from hexdyn.contact.options import ForceOptions, per_contact
from hexdyn.errors import InputError, ParameterError
from hexdyn.rotations import cross


@dataclass(frozen=True, eq=False)
class Cones:
    """The cones of k contacts: :class:`~hexdyn.contact.options.ForceOptions` made arrays.

    Attributes:
        normals: (k, 3) or (N, k, 3) unit contact normals, world frame.
        mu_eff: (k,) facet friction coefficients (:func:`effective_friction`).
        f_min: (k,) lower bounds of the normal forces, N.
        f_max: (k,) upper bounds of the normal forces, N (may be inf).
        n_facets: facets of each pyramid.
    """

    normals: np.ndarray
    mu_eff: np.ndarray
    f_min: np.ndarray
    f_max: np.ndarray
    n_facets: int

    def rows(self) -> tuple[np.ndarray, np.ndarray]:
        """``G`` (m, 3k) or (N, m, 3k) and ``h`` (m,) of :func:`constraint_rows`."""
        return constraint_rows(self.normals, self.mu_eff, self.f_min, self.f_max, self.n_facets)

    def project(self, forces: np.ndarray, samples: np.ndarray | None = None) -> np.ndarray:
        """:func:`project_into_cones` of forces (s, k, 3), of the given samples of the normals."""
        normals = (
            self.normals if self.normals.ndim == 2 or samples is None else self.normals[samples]
        )
        return project_into_cones(forces, normals, self.mu_eff, self.f_min, self.f_max)


def cones_of(
    options: ForceOptions, k: int, normals: Any = None, *, max_batch_dims: int = 2
) -> Cones:
    """The cones of k contacts under ``options``.

    Args:
        options: the force options (their ``mu`` must not be None).
        k: number of contacts, >= 1.
        normals: (3,), (k, 3) or (N, k, 3) contact normals, world frame (normalized here);
            default +z.
        max_batch_dims: 1 to refuse per-sample (N, k, 3) normals.

    Raises:
        InputError: bad normals.
        ParameterError: a per-contact option not of k values.
    """
    if options.mu is None:
        raise ParameterError("mu", None, "the friction cones need a friction coefficient mu > 0")
    mu = per_contact(options.mu, "mu", k)
    f_min = per_contact(options.f_min_N, "f_min_N", k)
    f_max = per_contact(options.f_max_N, "f_max_N", k)
    return Cones(
        normals=_check_normals(normals, k, max_batch_dims),
        mu_eff=effective_friction(mu, options.n_facets, options.pyramid),
        f_min=f_min,
        f_max=f_max,
        n_facets=options.n_facets,
    )


def _check_normals(normals: Any, k: int, max_batch_dims: int) -> np.ndarray:
    """Unit normals, shape (..., k, 3); default +z."""
    if normals is None:
        up = np.zeros((k, 3))
        up[:, 2] = 1.0
        return up
    n = vectors(normals, "normals", max_batch_dims)
    if n.ndim >= 2 and n.shape[-2] != k:
        raise InputError(f"normals must have {k} rows (one a contact), got shape {n.shape}")
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    if np.any(norm < 1e-12):
        raise InputError("normals must be nonzero vectors")
    n = n / norm
    return np.broadcast_to(n, (*n.shape[:-2], k, 3)) if n.ndim >= 2 else np.tile(n, (k, 1))


def tangent_basis(normals_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t1, t2) with (t1, t2, n) right-handed; for n = +z: t1 = x, t2 = y.

    Args:
        normals_world: (..., 3) unit normals.

    Returns:
        t1, t2: (..., 3) each.
    """
    n = np.asarray(normals_world, dtype=float)
    # seed x, or y for a normal close to x
    seed_x = np.abs(n[..., 0]) < 0.9
    seed = np.zeros(n.shape)
    seed[..., 0] = seed_x
    seed[..., 1] = ~seed_x
    t1 = seed - np.sum(seed * n, axis=-1, keepdims=True) * n
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    return t1, cross(n, t1)


def effective_friction(mu: Any, n_facets: int, pyramid: str) -> np.ndarray:
    """Friction coefficient of the pyramid's facets.

    The facets are ``d_j . f <= mu_eff (n . f)`` with ``d_j`` the unit tangent at angle
    ``2 pi j / n_facets`` from t1. ``"outer"`` (``mu_eff = mu``) circumscribes the cone: it
    admits a little more than the true cone (up to ``1/cos(pi/n)``). ``"inner"``
    (``mu_eff = mu cos(pi/n)``) is inscribed in it: every force it admits is inside the cone.

    Args:
        mu: friction coefficient(s), scalar or array.
        n_facets: number of facets, >= 3.
        pyramid: ``"inner"`` or ``"outer"``.

    Returns:
        ``mu_eff`` with the shape of ``mu``.
    """
    factor = np.cos(np.pi / n_facets) if pyramid == "inner" else 1.0
    return np.asarray(mu, dtype=float) * factor


def constraint_rows(
    normals: np.ndarray, mu_eff: np.ndarray, f_min: np.ndarray, f_max: np.ndarray, n_facets: int
) -> tuple[np.ndarray, np.ndarray]:
    """Inequalities ``G f <= h`` of k contacts, grouped by contact (see :class:`ForceProblem`).

    Args:
        normals: (..., k, 3) unit normals.
        mu_eff: (k,) facet friction coefficients.
        f_min: (k,) lower bounds of the normal forces, N.
        f_max: (k,) upper bounds of the normal forces, N (inf: no row).
        n_facets: facets per pyramid.

    Returns:
        G (..., m, 3k) and h (m,).
    """
    batch, k = normals.shape[:-2], normals.shape[-2]
    angles = 2.0 * np.pi * np.arange(n_facets) / n_facets
    cos, sin = np.cos(angles)[:, None], np.sin(angles)[:, None]
    r = n_facets + 2
    G = np.zeros((*batch, k, r, k, 3))
    if normals.ndim == 2 and np.all(normals == _UP):
        # +z: t1 = x, t2 = y, facet j is (cos, sin, -mu_eff), exactly as below
        index = np.arange(k)
        G[index, :n_facets, index, 0] = cos[:, 0]
        G[index, :n_facets, index, 1] = sin[:, 0]
        G[index, :n_facets, index, 2] = -mu_eff[:, None]
        G[index, n_facets, index, 2] = -1.0
        G[index, n_facets + 1, index, 2] = 1.0
    else:
        _cone_blocks(G, normals, mu_eff, cos, sin)
    G = G.reshape((*batch, k * r, 3 * k))
    h = np.zeros((k, r))
    h[:, n_facets] = -f_min
    h[:, n_facets + 1] = f_max
    kept = np.ones((k, r), dtype=bool)
    kept[:, n_facets] = f_min > 0.0
    kept[:, n_facets + 1] = np.isfinite(f_max)
    keep = kept.reshape(-1)
    return G[..., keep, :], h.reshape(-1)[keep]


def _cone_blocks(
    G: np.ndarray, normals: np.ndarray, mu_eff: np.ndarray, cos: np.ndarray, sin: np.ndarray
) -> None:
    """Write the pyramid rows of every contact into its block of G, in place.

    Args:
        G: (..., k, n_facets + 2, k, 3) zeros, the rows of each contact against its columns.
        normals: (..., k, 3) unit normals.
        mu_eff: (k,) facet friction coefficients.
        cos: (n_facets, 1) cosines of the facets' angles from t1.
        sin: (n_facets, 1) their sines.
    """
    n_facets = cos.shape[0]
    t1, t2 = tangent_basis(normals)
    for c in range(normals.shape[-2]):
        normal = normals[..., c, None, :]  # (..., 1, 3)
        block = G[..., c, :, c, :]  # (..., r, 3), a view of contact c's rows and columns
        directions = cos * t1[..., c, None, :] + sin * t2[..., c, None, :]  # (..., n, 3)
        block[..., :n_facets, :] = directions - mu_eff[c] * normal
        block[..., n_facets, :] = -normals[..., c, :]
        block[..., n_facets + 1, :] = normals[..., c, :]


#: The default contact normal, +z, world frame.
_UP = np.array([0.0, 0.0, 1.0])
_UP.flags.writeable = False


def project_into_cones(
    forces: np.ndarray,
    normals: np.ndarray,
    mu_eff: np.ndarray,
    f_min: np.ndarray,
    f_max: np.ndarray,
) -> np.ndarray:
    """Clip forces (..., k, 3) into their pyramids.

    The normal part is clipped to [f_min, f_max], the tangential part to a length of at most
    ``mu_eff f_n`` (a disc inside every facet), so the result satisfies every row of G.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # overflow ends as a non-finite status
        f_n = np.sum(forces * normals, axis=-1)
        tangential = forces - f_n[..., None] * normals
        f_n_clipped = np.clip(f_n, f_min, f_max)
        length = np.linalg.norm(tangential, axis=-1)
        limit = mu_eff * f_n_clipped
        scale = np.where(length > limit, limit / np.maximum(length, 1e-300), 1.0)
        return f_n_clipped[..., None] * normals + scale[..., None] * tangential


__all__ = ["effective_friction", "tangent_basis"]
