"""The exact limit surface's reference integral (slow and obvious), shared by tests/test_limit_surface_exact.py
and benchmarks/bench_limit_surface.py: the Coulomb load of a twist over a pressure disk, integrated in polar
coordinates about the twist's rotation centre, where the integrand is smooth."""

from __future__ import annotations

import numpy as np

__all__ = ["centre_polar_load", "graded_gauss_legendre"]


def graded_gauss_legendre(n):
    x, w = np.polynomial.legendre.leggauss(n)
    s = 0.5 * (x + 1)
    return s * s * (3 - 2 * s), 0.5 * w * 6 * s * (1 - s)      # smoothstep-graded nodes and weights on [0, 1]


def centre_polar_load(p, a, twists, nr=64, nb=512):
    """μ f_n-normalised (μ = 1, ∫p dA = 1) load (f_l, f_m, m_n) of the twists, integrating in polar
    coordinates (r, β) about the rotation centre c = ẑ × v/ω: there û = sign(ω)(−sin β, cos β) and
    (x × û)·ẑ = sign(ω)(c·e_β + r); the disk is r between the roots of |c + r e_β| = a."""
    sig, wsig = graded_gauss_legendre(nr)
    out = []
    for vx, vy, om in np.asarray(twists, float):
        if om == 0:
            v = np.hypot(vx, vy)
            out.append([vx / v, vy / v, 0.0])
            continue
        c = np.array([-vy, vx]) / om
        cc = c @ c
        if cc < a * a:
            beta = np.arange(nb) * 2 * np.pi / nb
            wb = np.full(nb, 2 * np.pi / nb)
        else:                    # only the rays from c that meet the disk
            b0, half = np.arctan2(-c[1], -c[0]), np.arcsin(a / np.sqrt(cc))
            sb, wsb = graded_gauss_legendre(nb)
            beta, wb = b0 - half + 2 * half * sb, 2 * half * wsb
        e = np.stack([np.cos(beta), np.sin(beta)], -1)
        ce = e @ c
        disc = np.sqrt(np.maximum(ce * ce - cc + a * a, 0))
        rp, rm = -ce + disc, np.maximum(-ce - disc, 0)
        r = rm[:, None] + (rp - rm)[:, None] * sig
        X = c + r[..., None] * e[:, None, :]
        W = p(np.hypot(X[..., 0], X[..., 1]) / a) / a ** 2 * r * (rp - rm)[:, None] * wsig * wb[:, None]
        sg = np.sign(om)
        out.append([sg * np.sum(W * -np.sin(beta)[:, None]), sg * np.sum(W * np.cos(beta)[:, None]),
                    sg * np.sum(W * (ce[:, None] + r))])
    return np.array(out)
