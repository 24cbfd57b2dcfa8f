"""Grasp quality metrics against an independent convex-hull computation (scipy.spatial.ConvexHull of primitive
wrenches built here from the contact frames, no pingrasp.friction code)."""

import itertools

import numpy as np
import pytest
import scipy.spatial

import pingrasp as pg
from pingrasp.friction.examples import example_4_1
from grasps import allegro_grasp, five_bar_grasp
from test_slip import grasp_contact_transforms


def frames(g):
    """(points, axes) of the contacts in B, read off ^P_BJ = [[Aᵀ, AᵀRᵀ], [0, Aᵀ]] with R = skew(r) (eq. 1.4)."""
    out = []
    for J in grasp_contact_transforms(g):
        A = J[:3, :3].T
        Rt = A @ J[:3, 3:]                          # Rᵀ = −skew(r)
        out.append((np.array([Rt[1, 2], Rt[2, 0], Rt[0, 1]]), A))
    return out


def primitive_wrenches(g, mu, K, rho, lam=None, model="cone", circumscribed=False):
    """Per contact: wrenches [f; τ/ρ] of unit normal force on a K-gon of the friction circle (inscribed: vertices
    on the circle; circumscribed: radius μ/cos(π/K)), plus the torsion tips ±λμ n (linearized model)."""
    sets = []
    for (p, A), c in zip(frames(g), g.contacts):
        l, m, n = A[:, 0], A[:, 1], A[:, 2]
        if c.kind == "frictionless":
            fs, ts = [n], [np.zeros(3)]
        else:
            r = mu / np.cos(np.pi / K) if circumscribed else mu
            fs = [n + r * (np.cos(2 * np.pi * k / K) * l + np.sin(2 * np.pi * k / K) * m) for k in range(K)]
            ts = [np.zeros(3)] * K
            if c.kind == "soft" and model == "linearized":
                fs += [n, n]
                ts += [lam * mu * n, -lam * mu * n]
        sets.append(np.array([np.r_[f, (np.cross(p, f) + t) / rho] for f, t in zip(fs, ts)]))
    return sets


def planar_wrenches(g, mu, rho):
    out = []
    for c in g.contacts:
        R = c.X_BP.rotation
        p = c.X_BP.translation
        l, n = R[:2, 0], R[:2, 2]
        ws = []
        for s in (1.0, -1.0):
            f = n + s * mu * l
            ws.append([f[0], f[1], (p[0] * f[1] - p[1] * f[0]) / rho])
        out.append(np.array(ws))
    return out


def hull_metrics(points):
    P = np.vstack([np.zeros((1, points.shape[1])), points])
    h = scipy.spatial.ConvexHull(P)
    return max(0.0, float((-h.equations[:, -1]).min())), float(h.volume)


def minkowski_points(sets):
    pts = [np.vstack([np.zeros((1, s.shape[1])), s]) for s in sets]
    return np.array([np.sum(c, axis=0) for c in itertools.product(*pts)])


def test_example_4_1_cone_against_hulls():
    g = example_4_1((1.0, 2.0, 3.0), R=1.0)
    mu = 0.5
    q = {K: pg.grasp_quality(g, model="cone", mu=mu, facets=K, torque_scale=1.0) for K in (8, 16)}
    for K in (8, 16):
        inner = hull_metrics(np.vstack(primitive_wrenches(g, mu, K, 1.0)))
        outer = hull_metrics(np.vstack(primitive_wrenches(g, mu, K, 1.0, circumscribed=True)))
        # the polyhedral values are those of the same inner polytope
        assert q[K].epsilon_bounds_L1[0] == pytest.approx(inner[0], rel=1e-9)
        assert q[K].volume_L1 == pytest.approx(inner[1], rel=1e-9)
        # the exact ε lies between the inscribed and circumscribed cones' values
        assert inner[0] - 1e-12 <= q[K].epsilon_L1 <= outer[0] + 1e-12
        assert inner[1] <= outer[1]
    # the exact value does not depend on the facets; the polyhedral ones converge to it from below
    assert q[8].epsilon_L1 == pytest.approx(q[16].epsilon_L1, rel=1e-8)
    assert q[8].epsilon_bounds_L1[0] < q[16].epsilon_bounds_L1[0] <= q[16].epsilon_L1
    assert q[8].volume_L1 < q[16].volume_L1
    inner24 = hull_metrics(np.vstack(primitive_wrenches(g, mu, 24, 1.0)))
    outer24 = hull_metrics(np.vstack(primitive_wrenches(g, mu, 24, 1.0, circumscribed=True)))
    assert inner24[0] <= q[8].epsilon_L1 <= outer24[0]
    assert outer24[0] - inner24[0] < 0.02 * inner24[0]


def test_example_4_1_Linf_against_minkowski_hull():
    g = example_4_1((1.0, 1.0, 1.0))
    mu = 0.5
    q = pg.grasp_quality(g, model="cone", mu=mu, facets=4, torque_scale=1.0, volume_Linf=True)
    inner = hull_metrics(minkowski_points(primitive_wrenches(g, mu, 4, 1.0)))
    outer = hull_metrics(minkowski_points(primitive_wrenches(g, mu, 4, 1.0, circumscribed=True)))
    assert q.epsilon_bounds_Linf[0] == pytest.approx(inner[0], rel=1e-8)
    assert q.volume_Linf == pytest.approx(inner[1], rel=1e-8)
    assert inner[0] - 1e-12 <= q.epsilon_Linf <= outer[0] + 1e-12
    q2 = pg.grasp_quality(g, model="cone", mu=mu, facets=8, torque_scale=1.0)
    assert q2.epsilon_Linf == pytest.approx(q.epsilon_Linf, rel=1e-8)     # exact: independent of the facets
    assert q.epsilon_Linf >= q.epsilon_L1


def test_soft_linearized_against_hulls():
    g = allegro_grasp(seed=3, kinds=("soft", "point", "point", "soft"), preload=1.0)
    mu = 0.8
    m_max = [2.5 * (abs(c.wrench[5]) + 0.01 * c.wrench[2]) if c.kind == "soft" else None for c in g.contacts]
    lams = [m / (mu * c.wrench[2]) if m else None for m, c in zip(m_max, g.contacts)]
    q = pg.grasp_quality(g, model="linearized", mu=mu, m_max=m_max, facets=8)
    rho = q.torque_scale
    pts = [p for p, _ in frames(g)]
    assert rho == pytest.approx(max(np.linalg.norm(p) for p in pts), rel=1e-12)
    # one λ per contact: build the sets contact by contact
    inner_sets, outer_sets = [], []
    for i, c in enumerate(g.contacts):
        sub = [primitive_wrenches(g, mu, 8, rho, lam=lams[i] or 0.0, model="linearized")[i]]
        inner_sets += sub
        outer_sets += [primitive_wrenches(g, mu, 8, rho, lam=lams[i] or 0.0, model="linearized", circumscribed=True)[i]]
    inner = hull_metrics(np.vstack(inner_sets))
    outer = hull_metrics(np.vstack(outer_sets))
    assert q.epsilon_bounds_L1[0] == pytest.approx(inner[0], rel=1e-8)
    assert q.volume_L1 == pytest.approx(inner[1], rel=1e-8)
    assert inner[0] - 1e-12 <= q.epsilon_L1 <= outer[0] + 1e-12
    # the ellipse contains the linearized surface: larger ε
    qe = pg.grasp_quality(g, model="ellipse", mu=mu, m_max=m_max, facets=8)
    assert qe.epsilon_L1 >= q.epsilon_L1 - 1e-12
    # σ of the scaled grasp map, independently
    cols = []
    for (p, A), c in zip(frames(g), g.contacts):
        for k in {"point": [0, 1, 2], "soft": [0, 1, 2, 5]}[c.kind]:
            if k < 3:
                f = A[:, k]
                cols.append(np.r_[f, np.cross(p, f) / rho])
            else:
                cols.append(np.r_[np.zeros(3), A[:, 2] / rho])
    sv = np.linalg.svd(np.array(cols).T, compute_uv=False)
    assert q.sigma_min == pytest.approx(sv[5], rel=1e-10)
    assert q.isotropy == pytest.approx(sv[5] / sv[0], rel=1e-10)


def test_planar_exact_polygons():
    g = five_bar_grasp(kind="point")
    mu = 0.6
    q = pg.grasp_quality(g, model="cone", mu=mu, volume_Linf=True)
    sets = planar_wrenches(g, mu, q.torque_scale)
    e1, v1 = hull_metrics(np.vstack(sets))
    ei, vi = hull_metrics(minkowski_points(sets))
    # planar friction cones are exact polygons: everything agrees
    assert q.epsilon_L1 == pytest.approx(e1, rel=1e-7) and q.volume_L1 == pytest.approx(v1, rel=1e-10)
    assert q.epsilon_Linf == pytest.approx(ei, rel=1e-7) and q.volume_Linf == pytest.approx(vi, rel=1e-10)


def test_no_force_closure():
    J = [np.eye(6)[:, [2]], np.eye(6)[:, [2]]]
    JB = [np.eye(6), np.diag([-1.0, 1, -1, -1, 1, -1])]
    g = pg.Grasp.from_matrices(J_theta=J, J_B=JB, kinds=["frictionless"] * 2, joint_stiffness=np.eye(2),
                               forces=[[1.0], [1.0]])
    q = pg.grasp_quality(g, model="cone")
    assert q.epsilon_L1 == 0 and q.epsilon_Linf == 0 and not q.force_closure
    assert q.sigma_min == 0 and q.isotropy == 0


def test_quality_errors():
    g = example_4_1()
    with pytest.raises(pg.InvalidGraspError, match="model must be one of"):
        pg.grasp_quality(g, model="exact", mu=0.5)
    with pytest.raises(pg.InvalidGraspError, match="facets"):
        pg.grasp_quality(g, model="cone", mu=0.5, facets=2)
    with pytest.raises(pg.InvalidGraspError, match="torque_scale"):
        pg.grasp_quality(g, model="cone", mu=0.5, torque_scale=0)
    with pytest.raises(pg.InvalidGraspError, match="friction coefficient"):
        pg.grasp_quality(g, model="cone")
