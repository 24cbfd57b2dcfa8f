"""Slip measures (thesis §4.3–4.4, SPEC §6): the worked examples 4.1–4.3 and independent references.

Sign conversions (docs/slip.md): the thesis's contact axes have the normal out of the object; SPEC's frames
keep l and flip m and n. Appendices B.1 and B.3 write forces on the finger (δf = +K_p J δx), Ex. 4.3 forces on
the object. So B.1/B.3 components (l, m, n) become (−l, m, n) in SPEC, Ex. 4.3's become (l, −m, −n, …, −m_n).
"""

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.friction.examples import example_4_1, example_4_2, example_4_3
from grasps import allegro_grasp, ex32_grasp, five_bar_grasp


def grasp_contact_transforms(g):
    """^P_BJ_i as the grasp holds them, (n_c, 6, 6): ``contact_transforms`` (restructured core), the J_B given to
    from_matrices (``A``), or X_BP⁻¹'s action."""
    A = getattr(g, "contact_transforms", None)
    if A is None:
        A = g.A if hasattr(g, "A") else [c.X_BP.inverse().action for c in g.contacts]
    return np.asarray(A, dtype=float)

# ---------------------------------------------------------------------------------------------
# independent references (no code shared with pingrasp.friction)
# ---------------------------------------------------------------------------------------------


def reference_delta_f(grasp, f_b):
    """δf_i = −K_p,i· ^P_BJ K_e⁻¹ f_b (eq. 4.5) per contact in full contact coordinates, from grasp_stiffness."""
    s = pg.grasp_stiffness(grasp)
    d = 3 if grasp.planar else 6
    A = grasp_contact_transforms(grasp)
    if grasp.planar:
        P = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0], [0, 0, 0, 0, -1.0, 0]])
        A = P @ A @ np.eye(6)[:, [0, 1, 5]]
    dx = np.linalg.solve(s.K_e, f_b)
    Jdx = np.concatenate([A[i] @ dx for i in range(len(grasp.contacts))])
    return (-s.K_p @ Jdx).reshape(len(grasp.contacts), d), dx


def reference_alpha(model, f_l, f_m, f_n, m_n, mu, A):
    """α of eqs. 4.9 (cone), 4.12 (linearized), the ellipse of eq. 4.3 and the decoupled model of eq. 4.2 at
    the new normal force, with the torsion limit m_max' = μ f_n' / A."""
    ft = np.hypot(f_l, f_m)
    if f_n <= 0:
        return np.inf
    if model == "cone" or A == 0:
        return ft / (mu * f_n)
    m_lim = mu * f_n / A
    if model == "linearized":
        return (ft + A * abs(m_n)) / (mu * f_n)
    if model == "ellipse":
        return np.sqrt((ft / (mu * f_n)) ** 2 + (m_n / m_lim) ** 2)
    if model == "decoupled":
        return max(ft / (mu * f_n), abs(m_n) / m_lim)
    raise ValueError(model)


def friction_components(grasp, wrench):
    """(f_l, f_m, f_n, m_n) of a full contact-coordinate wrench (planar [l, n, ω]: no f_m, no torsion)."""
    if grasp.planar:
        return wrench[0], 0.0, wrench[1], 0.0
    return wrench[0], wrench[1], wrench[2], wrench[5]


def full_forces(grasp):
    P = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0], [0, 0, 0, 0, -1.0, 0]])
    return np.array([(P if grasp.planar else np.eye(6)) @ c.wrench for c in grasp.contacts])


def allegro(seed=3):
    g = allegro_grasp(seed=seed, kinds=("soft", "point", "frictionless", "soft"), preload=1.0)
    # torsion limits that hold the helper's random nominal torsions (~0.1 N·m) inside the surfaces
    m_max = [2.5 * (abs(c.wrench[5]) + 0.01 * c.wrench[2]) if c.kind == "soft" else None for c in g.contacts]
    return g, dict(mu=0.8, m_max=m_max)


def scaled_loads(grasp, n, seed, size=1.0):
    """Random loads whose contact force changes are about ``size`` times the preload."""
    rng = np.random.default_rng(seed)
    d = 3 if grasp.planar else 6
    F = rng.normal(size=(n, d))
    df, _ = reference_delta_f(grasp, np.eye(d)[0])
    scale = np.mean([np.abs(reference_delta_f(grasp, e)[0]).max() for e in np.eye(d)])
    f0 = np.abs(full_forces(grasp)).max()
    return F * size * f0 / scale


# ---------------------------------------------------------------------------------------------
# Example 4.1 (Appendix B.1)
# ---------------------------------------------------------------------------------------------

def test_example_4_1_Ke_and_dx_of_B1():
    rng = np.random.default_rng(41)
    for _ in range(5):
        k11, k22, k33 = rng.uniform(1, 3, 3)
        k12, k13 = rng.uniform(-0.5, 0.5, 2)
        K = np.array([[k11, k12, k13], [k12, k22, 0.0], [k13, 0.0, k33]])
        R, df, f = rng.uniform(0.5, 2), rng.uniform(0.05, 0.3), rng.uniform(1, 2)
        g = example_4_1(K, f=f, R=R)
        Ke = pg.grasp_stiffness(g).K_e
        h = 1.5
        expected = np.array([
            [h * (k22 + k33), 0, 0, h * k12 * R, 0, h * k13 * R],
            [0, 3 * k11, 0, 0, -3 * k12 * R, 0],
            [0, 0, h * (k22 + k33), -h * k13 * R, 0, h * k12 * R],
            [h * k12 * R, 0, -h * k13 * R, h * k11 * R ** 2, 0, 0],
            [0, -3 * k12 * R, 0, 0, 3 * k22 * R ** 2, 0],
            [h * k13 * R, 0, h * k12 * R, 0, 0, h * k11 * R ** 2]])
        np.testing.assert_allclose(Ke, expected, atol=1e-12)
        s = pg.slip_analysis(g, [-df, -df, 0, 0, 0, 0], model="cone", mu=1.0)
        den = k11 * k22 + k11 * k33 - k12 ** 2 - k13 ** 2
        dx_B1 = [-2 * k11 * df / (3 * den), -k22 * df / (3 * (k11 * k22 - k12 ** 2)), 0,
                 2 * k12 * df / (3 * R * den), -k12 * df / (3 * R * (k11 * k22 - k12 ** 2)),
                 2 * k13 * df / (3 * R * den)]
        np.testing.assert_allclose(s.dx_b, dx_B1, atol=1e-12)


def test_example_4_1_forces_and_alpha_eq_4_10():
    rng = np.random.default_rng(410)
    for _ in range(10):
        k11, k22, k33 = rng.uniform(0.5, 3, 3)
        f, df, mu = rng.uniform(1, 2), rng.uniform(0.05, 0.5), rng.uniform(0.3, 1.2)
        g = example_4_1((k11, k22, k33), f=f)
        s = pg.slip_analysis(g, [-df, -df, 0, 0, 0, 0], model="cone", mu=mu)
        # B.1 (forces on the finger, thesis axes) -> SPEC (on the object): (l, m, n) -> (-l, m, n)
        c = k22 + k33
        f1 = [df / 3, 0, f - 2 * k33 * df / (3 * c)]
        f2 = [df / 3, -k22 * df / (np.sqrt(3) * c), f + k33 * df / (3 * c)]
        f3 = [df / 3, k22 * df / (np.sqrt(3) * c), f + k33 * df / (3 * c)]
        for got, want in zip(s.forces, (f1, f2, f3)):
            np.testing.assert_allclose(got, want, atol=1e-12)
        # eq. 4.10, α₁ (μ restored)
        alpha1 = c * df / (mu * ((3 * f - 2 * df) * k33 + 3 * f * k22))
        assert s.alpha[0] == pytest.approx(alpha1, rel=1e-12)
        # α₂ = α₃ from eq. 4.9 with B.1's forces; eq. 4.10's printed α₂ drops f_m and μ (thesis-notes)
        alpha2 = np.hypot(df / 3, k22 * df / (np.sqrt(3) * c)) / (mu * (f + k33 * df / (3 * c)))
        np.testing.assert_allclose(s.alpha[1:], [alpha2, alpha2], rtol=1e-12)
        printed_alpha2 = c * df / ((3 * f + df) * k33 + 3 * f * k22)
        assert abs(printed_alpha2 - alpha2) > 1e-3 * alpha2
        # the slip criterion below eq. 4.10 (μ = 1): finger 1 reaches α = 1 at df = 3f(k22+k33)/(k22+3k33)
        lim = pg.max_load(g, [-1, -1, 0, 0, 0, 0], model="cone", mu=1.0)
        assert lim.contact_magnitudes[0] == pytest.approx(3 * f * c / (k22 + 3 * k33), rel=1e-10)


def test_example_4_1_fingers_2_3_worse_for_equal_stiffness():
    # thesis-notes: with k22 = k33 and small df, fingers 2 and 3 are worse than finger 1 (not what eq. 4.10 says)
    g = example_4_1((1.0, 1.0, 1.0), f=1.0)
    s = pg.slip_analysis(g, [-0.05, -0.05, 0, 0, 0, 0], model="cone", mu=1.0)
    assert s.alpha[1] > s.alpha[0] and s.worst_contact == 1
    assert s.alpha[1] == pytest.approx(s.alpha[2], rel=1e-12)


# ---------------------------------------------------------------------------------------------
# Example 4.2 (Appendix B.3, eqs. 4.18–4.20), planar
# ---------------------------------------------------------------------------------------------

def test_example_4_2_B4_to_B6_and_4_18_to_4_20():
    rng = np.random.default_rng(42)
    for _ in range(10):
        k1, k2 = rng.uniform(0.5, 3, 2)
        mu1, mu2 = rng.uniform(0.5, 0.7, 2)
        fn, w = rng.uniform(2, 4), rng.uniform(0.5, 1.5)
        fx, fy, dm = rng.uniform(-0.2, 0.2, 3)
        g = example_4_2(k1, k2, f_n=fn, w=w)
        st = pg.grasp_stiffness(g)
        np.testing.assert_allclose(st.K_b, [[k1 / 2, 0, -k1 / 2], [0, (k1 + 4 * k2) / 2, 0],
                                            [-k1 / 2, 0, (k1 + 4 * k2) / 2]], atol=1e-12)          # B.4
        s = pg.slip_analysis(g, [fx, fy, dm], model="cone", mu=[mu1, mu2])
        np.testing.assert_allclose(s.dx_b, [(4 * fx * k2 + (dm + fx) * k1) / (2 * k1 * k2),
                                            2 * fy / (k1 + 4 * k2), (dm + fx) / (2 * k2)], atol=1e-12)  # B.5
        # B.6 (thesis (n, l), force on the finger) -> SPEC (l, n) on the object: (−δf_l, δf_n)
        q = 2 * k1 + 8 * k2
        n1, l1 = -((fx + fy) * k1 + 4 * fx * k2) / q, (dm - fy) / 2
        n2, l2 = ((fx - fy) * k1 + 4 * fx * k2) / q, (dm + fy) / 2
        np.testing.assert_allclose(s.delta_f[0], [-l1, n1], atol=1e-12)
        np.testing.assert_allclose(s.delta_f[1], [-l2, n2], atol=1e-12)
        # eq. 4.18 (first order, eq. 4.15)
        dV1 = 0.5 * (dm - fy) + mu1 * ((fx + fy) * k1 + 4 * fx * k2) / q
        dV2 = -0.5 * (dm + fy) - mu2 * ((fx - fy) * k1 + 4 * fx * k2) / q
        np.testing.assert_allclose(s.delta_V_linear, [dV1, dV2], atol=1e-12)
        # eq. 4.19 (q = [x, y, θz]) and eq. 4.20
        u1 = [-(1 - mu1) * k1 / 4, -(1 - mu1) * k1 / 4 - k2, (1 - mu1) * k1 / 4 + k2]
        u2 = [(1 - mu2) * k1 / 4, -(1 - mu2) * k1 / 4 - k2, -(1 - mu2) * k1 / 4 - k2]
        np.testing.assert_allclose(s.u, [u1, u2], atol=1e-12)
        dq = rng.normal(size=3)
        dV_420 = [k1 / 4 * (1 - mu1) * (-dq[0] - dq[1] + dq[2]) + k2 * (-dq[1] + dq[2]),
                  k1 / 4 * (1 - mu2) * (dq[0] - dq[1] - dq[2]) - k2 * (dq[1] + dq[2])]
        np.testing.assert_allclose(s.u @ dq, dV_420, atol=1e-12)
        np.testing.assert_allclose(s.dV, s.u @ s.dx_b, atol=1e-14)
        assert not s.nonsmooth.any()


# ---------------------------------------------------------------------------------------------
# Example 4.3 (Table 4.3 and its footnote)
# ---------------------------------------------------------------------------------------------

def test_example_4_3_table_4_3():
    g = example_4_3()
    f_b = [0.5, 0.5, 0, 0.2, 0, 0]
    s = pg.slip_analysis(g, f_b, model="linearized", mu=0.7, m_max=0.7 * 2 / 3.0)   # A = μ f_n / m_max = 3
    # thesis δf_p1 = [0.25, 0, 0.5, 0, 0, 0.1], δf_p2 = [-0.25, 0, 0, 0, 0, -0.1] -> SPEC (l, -m, -n, -m_n)
    np.testing.assert_allclose(s.delta_f[0], [0.25, 0, -0.5, -0.1], atol=1e-12)
    np.testing.assert_allclose(s.delta_f[1], [-0.25, 0, 0, 0.1], atol=1e-12)
    np.testing.assert_allclose(s.alpha, [1.0, 0.75], atol=1e-12)
    np.testing.assert_allclose(s.delta_V, [0.4, 0.05], atol=1e-12)
    np.testing.assert_allclose(s.delta_V_linear, [0.4, 0.05], atol=1e-12)   # eq. 4.23 (m_n = 0: A|δm_n|)
    assert s.worst_contact == 0
    assert s.nonsmooth.all()                 # m_n = 0 at f₀: the |m_n| kink of eq. 4.21


def test_example_4_3_footnote_point_contacts():
    g = example_4_3()
    s = pg.slip_analysis(g, [0.5, 0.5, 0, 0.2, 0, 0], model="cone", mu=0.7)
    np.testing.assert_allclose(s.alpha, [0.714, 0.536], atol=5e-4)        # printed 0.71, 0.54
    np.testing.assert_allclose(s.alpha, [0.75 / 1.05, 0.75 / 1.4], rtol=1e-12)
    np.testing.assert_allclose(s.delta_V, [0.1, -0.25], atol=1e-12)


def test_example_4_3_other_models():
    g = example_4_3()
    m_max = 1.4 / 3
    for model in ("ellipse", "decoupled"):
        s = pg.slip_analysis(g, [0.5, 0.5, 0, 0.2, 0, 0], model=model, mu=0.7, m_max=m_max)
        for i, (f, fn_new) in enumerate(((-0.75, 1.5), (0.75, 2.0))):
            want = reference_alpha(model, f, 0, fn_new, [-0.1, 0.1][i], 0.7, 3.0)
            assert s.alpha[i] == pytest.approx(want, rel=1e-12)


# ---------------------------------------------------------------------------------------------
# general grasps against the independent references
# ---------------------------------------------------------------------------------------------

GRASPS = {
    "allegro": allegro,
    "five_bar": lambda: (five_bar_grasp(kind="point"), dict(mu=0.6)),
    "ex43": lambda: (example_4_3(), dict(mu=0.7, m_max=1.4 / 3)),
    "jpl_soft": lambda: (__import__("grasps").jpl_rivet_grasp(kind="soft", preload=1.0), dict(m_max=0.01)),
    "jpl_complete": lambda: (__import__("grasps").jpl_rivet_grasp(kind="complete", preload=1.0), dict(m_max=0.01)),
}


@pytest.mark.parametrize("name", sorted(GRASPS))
@pytest.mark.parametrize("model", ["linearized", "ellipse", "decoupled", "cone"])
def test_measures_against_reference(name, model):
    g, kw = GRASPS[name]()
    F = scaled_loads(g, 6, seed=7, size=0.6)
    s = pg.slip_analysis(g, F, model=model, **kw)
    f0 = full_forces(g)
    st = pg.grasp_stiffness(g)
    mus = kw.get("mu")
    for k, f_b in enumerate(F):
        df, dx = reference_delta_f(g, f_b)
        np.testing.assert_allclose(s.dx_b[k], dx, rtol=1e-9, atol=1e-12 * np.abs(dx).max())
        for i, c in enumerate(g.contacts):
            rows = np.nonzero(np.any(np.abs((np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0],
                                                         [0, 0, 0, 0, -1.0, 0]]) if g.planar else np.eye(6))
                                            @ c.H.T) > 0.5, axis=1))[0]
            np.testing.assert_allclose(s.delta_f[i][k], df[i][rows], atol=1e-10 * max(1, np.abs(df).max()))
            f = f0[i] + df[i]
            fl, fm, fn, mn = friction_components(g, f)
            assert s.normal_force[k, i] == pytest.approx(fn, abs=1e-12)
            if c.kind == "frictionless":
                assert s.alpha[k, i] == (0.0 if fn > 0 else np.inf)
                continue
            mu = mus if np.ndim(mus) == 0 and mus is not None else c.contact.mu
            A = 0.0
            if c.kind in ("soft", "complete") and not g.planar and model != "cone":
                mm = kw.get("m_max")
                mm = mm[i] if isinstance(mm, list) else mm
                mm = c.contact.m_max if mm is None else mm
                A = mu * friction_components(g, f0[i])[2] / mm
            want = reference_alpha(model, fl, fm, fn, mn, mu, A)
            assert s.alpha[k, i] == pytest.approx(want, rel=1e-10)
            # δV with V = μ f_n (α − 1) (eqs. 4.14/4.22 generalised)
            fl0, fm0, fn0, mn0 = friction_components(g, f0[i])
            V = mu * fn * (want - 1) if fn > 0 else None
            V0 = mu * fn0 * (reference_alpha(model, fl0, fm0, fn0, mn0, mu, A) - 1)
            if V is not None:
                assert s.delta_V[k, i] == pytest.approx(V - V0, rel=1e-9, abs=1e-12)
    # equilibrium: Σ ^P_BJᵀ δf = −K_b δx_b always; = −f_b only without K_J (preload note, docs/slip.md)
    J = pg.friction.contact_maps(g)
    full = np.stack([reference_delta_f(g, f)[0] for f in F])
    total = np.einsum("iab,kia->kb", J, full)
    np.testing.assert_allclose(total, -s.dx_b @ st.K_b.T, atol=1e-9 * np.abs(F).max())
    if np.abs(st.K_J).max() == 0:
        np.testing.assert_allclose(total, -F, atol=1e-9 * np.abs(F).max())


def test_preload_discrepancy_is_K_J_dx():
    g, kw = allegro()
    st = pg.grasp_stiffness(g)
    assert np.abs(st.K_J).max() > 1e-6 * np.abs(st.K_b).max()
    F = scaled_loads(g, 3, seed=1)
    s = pg.slip_analysis(g, F, **kw)
    J = pg.friction.contact_maps(g)
    full = np.stack([reference_delta_f(g, f)[0] for f in F])
    resid = np.einsum("iab,kia->kb", J, full) + F
    np.testing.assert_allclose(resid, s.dx_b @ st.K_J.T, atol=1e-9 * np.abs(F).max())


def test_limit_surface_gauges_agree():
    if not hasattr(pg, "limit_surface"):
        pytest.skip("pg.limit_surface (branch friction-ls) not merged yet")
    g, kw = allegro()
    F = scaled_loads(g, 4, seed=11, size=0.5)
    for model in ("linearized", "ellipse", "decoupled"):
        s = pg.slip_analysis(g, F, model=model, **kw)
        for i, c in enumerate(g.contacts):
            if c.kind != "soft":
                continue
            fn0 = c.wrench[2]
            lam = kw["m_max"][i] / (kw["mu"] * fn0)
            for k in range(F.shape[0]):
                fn = s.normal_force[k, i]
                ls = pg.limit_surface(model, kw["mu"], fn, m_max=lam * kw["mu"] * fn)
                assert float(ls.gauge(s.friction_load[k, i])) == pytest.approx(s.alpha[k, i], rel=1e-9)


def test_first_order_measures_against_finite_differences():
    g, kw = allegro(seed=5)
    F = scaled_loads(g, 4, seed=5)
    for model in ("linearized", "ellipse", "decoupled", "cone"):
        s0 = pg.slip_analysis(g, F, model=model, **kw)
        assert not s0.nonsmooth[[0, 1, 3]].any()
        eps = 1e-5      # central difference of the exact δV (smooth here): second-order accurate
        sp = pg.slip_analysis(g, eps * F, model=model, **kw)
        sm = pg.slip_analysis(g, -eps * F, model=model, **kw)
        np.testing.assert_allclose((sp.delta_V - sm.delta_V) / (2 * eps), s0.delta_V_linear, rtol=1e-6, atol=1e-9)
        # u is the gradient of δV_lin with respect to δx_b (eq. 4.16), dV = u·δx_b (eq. 4.17)
        np.testing.assert_allclose(s0.delta_V_linear, s0.dx_b @ s0.u.T, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(s0.dV, s0.delta_V_linear, rtol=1e-9, atol=1e-12)


def test_first_order_at_a_kink_is_one_sided():
    # Ex. 4.3 has m_n = 0 at f₀: eq. 4.23 keeps A|δm_n|, which is what δV_lin is (positively homogeneous)
    g = example_4_3()
    f_b = np.array([0.5, 0.5, 0, 0.2, 0, 0])
    for t in (1e-3, 1.0):
        a = pg.slip_analysis(g, t * f_b, mu=0.7, m_max=1.4 / 3)
        b = pg.slip_analysis(g, -t * f_b, mu=0.7, m_max=1.4 / 3)
        np.testing.assert_allclose(a.delta_V_linear, t * np.array([0.4, 0.05]), atol=1e-12)
        # −f_b: the f_l (−0.25, −0.25) and f_n (0.35, 0) terms change sign, the torsion term A|δm_n| = 0.3 does not
        np.testing.assert_allclose(b.delta_V_linear, t * np.array([0.25 + 0.3 - 0.35, 0.25 + 0.3]), atol=1e-12)


def test_single_and_batch_agree_and_results_are_read_only():
    g, kw = allegro()
    F = scaled_loads(g, 3, seed=2)
    b = pg.slip_analysis(g, F, **kw)
    for k in range(3):
        s = pg.slip_analysis(g, F[k], **kw)
        np.testing.assert_allclose(s.alpha, b.alpha[k], rtol=1e-13)      # (BLAS may order sums differently)
        np.testing.assert_allclose(s.delta_f[0], b.delta_f[0][k], rtol=1e-13, atol=1e-15)
        assert s.worst_contact == b.worst_contact[k]
    with pytest.raises(ValueError):
        b.alpha[0, 0] = 1.0
    with pytest.raises(ValueError):
        b.delta_f[0][0, 0] = 1.0
    d = b.as_dict()
    assert d["contacts"] == list(b.contacts) and len(d["delta_f"]) == 4


def test_separating_contacts():
    g, kw = allegro()
    # a large load pulling the object away from the frictionless contact
    D = scaled_loads(g, 50, seed=9, size=20.0)
    s = pg.slip_analysis(g, D, **kw)
    sep = s.separating
    assert sep.any()
    assert np.all(np.isinf(s.alpha[sep]))
    assert np.all(s.normal_force[sep] <= 0)
    assert np.all(s.worst_contact[sep.any(axis=1)] == np.argmax(s.alpha[sep.any(axis=1)], axis=1))


# ---------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------

def test_bad_loads():
    g, kw = allegro()
    with pytest.raises(pg.InvalidGraspError, match="NaN"):
        pg.slip_analysis(g, [np.nan, 0, 0, 0, 0, 0], **kw)
    with pytest.raises(pg.InvalidGraspError, match="6 components"):
        pg.slip_analysis(g, [1.0, 0, 0], **kw)
    with pytest.raises(pg.InvalidGraspError, match="6 components"):
        pg.slip_analysis(g, np.zeros((2, 3, 6)), **kw)
    with pytest.raises(pg.InvalidGraspError, match="numeric"):
        pg.slip_analysis(g, "up", **kw)
    with pytest.raises(pg.InvalidGraspError, match="model must be one of"):
        pg.slip_analysis(g, np.zeros(6), model="exact", **kw)


def test_missing_friction_parameters_name_the_contact():
    g, kw = allegro()
    with pytest.raises(pg.InvalidGraspError, match="contact finger 'index' .*m_max"):
        pg.slip_analysis(g, np.zeros(6), mu=0.8)
    with pytest.raises(pg.InvalidGraspError, match="contact finger 'index' .*friction coefficient"):
        pg.slip_analysis(g, np.zeros(6))
    # the cone needs no torsion limit
    pg.slip_analysis(g, np.zeros(6), model="cone", mu=0.8)
    with pytest.raises(pg.InvalidGraspError, match="m_max of contact finger 'thumb' must be a positive"):
        pg.slip_analysis(g, np.zeros(6), mu=0.8, m_max=[0.3, None, None, 0.0])
    with pytest.raises(pg.InvalidGraspError, match="mu of contact finger 'middle'"):
        pg.slip_analysis(g, np.zeros(6), mu=[0.8, -1, None, 0.8], m_max=0.01)
    with pytest.raises(pg.InvalidGraspError, match="one entry per contact"):
        pg.slip_analysis(g, np.zeros(6), mu=[0.8, 0.8], m_max=0.01)


def test_soft_contact_without_preload_is_refused():
    g = example_4_3()
    s = pg.slip_analysis(g, np.zeros(6), mu=0.7, m_max=0.5)
    assert np.all(s.alpha < 1)
    zero = pg.Grasp.from_matrices(J_theta=[np.eye(6)[:, [0, 1, 2, 5]]], J_B=[np.eye(6)], kinds=["soft"],
                                  joint_stiffness=np.eye(4), forces=[[0, 0, 0, 0]])
    with pytest.raises(pg.InvalidGraspError, match="f_n = 0 <= 0"):
        pg.slip_analysis(zero, np.zeros(6), mu=0.5, m_max=0.1)


def test_load_outside_the_range_of_a_singular_Ke():
    g = ex32_grasp()     # Example 3.2: K_e singular about x (θx)
    assert not pg.analyze(pg.grasp_stiffness(g).K_e).force_closure
    with pytest.raises(pg.SingularConfigurationError, match=r"cannot resist.*\+1\.00 mx"):
        pg.slip_analysis(g, [0, 0, 0, 1.0, 0, 0], mu=0.5)
    with pytest.raises(pg.SingularConfigurationError, match=r"f_b\[1\]"):
        pg.slip_analysis(g, [[0, 0, 0.1, 0, 0, 0], [0, 0, 0, 1.0, 0, 0]], mu=0.5)
    s = pg.slip_analysis(g, [0, 0, 0.1, 0, 0, 0], mu=0.5)          # inside the range: fine
    assert np.all(np.isfinite(s.alpha))


def test_docstring_examples_of_the_friction_modules_run():
    import doctest
    import importlib
    for name in ("norms", "slip", "limits", "strategies", "internal_forces", "quality", "examples", "plots",
                 "cli_slip"):
        mod = importlib.import_module(f"pingrasp.friction.{name}")
        failed, _ = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert failed == 0, f"doctest failures in pingrasp.friction.{name}"


def test_memoised_friction_terms_follow_the_arguments():
    g = example_4_3()
    f_b = [0.5, 0.5, 0, 0.2, 0, 0]
    a = pg.slip_analysis(g, f_b, mu=0.7, m_max=1.4 / 3)
    b = pg.slip_analysis(g, f_b, mu=0.7, m_max=[1.4 / 3, 2.8 / 3])
    c = pg.slip_analysis(g, f_b, mu=np.array([0.7, 0.7]), m_max=1.4 / 3)
    assert a.alpha[1] != b.alpha[1] and a.alpha[0] == b.alpha[0]
    np.testing.assert_array_equal(a.alpha, c.alpha)
    with pytest.raises(pg.InvalidGraspError, match="model must be one of"):
        pg.slip_analysis(g, f_b, model=["cone"], mu=0.7)
    with pytest.raises(pg.InvalidGraspError, match="mu of contact"):
        pg.slip_analysis(g, f_b, mu=np.nan, m_max=0.5)
