"""Strategies (thesis §4.5): sensitivities against finite differences, Tables 4.1/4.2/4.4 recomputed, and the
internal-force optimisation against an independent second-order cone program (cvxpy, optional)."""

import numpy as np
import pytest

import pingrasp as pg
from pingrasp.friction.examples import example_4_1, example_4_2, example_4_3
from grasps import allegro_grasp, ex32_grasp, five_bar_grasp
from test_slip import grasp_contact_transforms


def allegro(seed=3, kinds=("soft", "point", "frictionless", "soft")):
    g = allegro_grasp(seed=seed, kinds=kinds, preload=1.0)
    return g, dict(mu=0.8, m_max=[2.5 * (abs(c.wrench[5]) + 0.01 * c.wrench[2]) if c.kind == "soft" else None
                                  for c in g.contacts])


def sym(m, i, j):
    E = np.zeros((m, m))
    E[i, j] = E[j, i] = 1.0
    return E


CASES = {
    "ex43_full": lambda: (example_4_3(), dict(mu=0.7, m_max=1.4 / 3), "full", np.array([0.5, 0.5, 0, 0.2, 0, 0])),
    "allegro_intra": lambda: (*allegro(), "intra", np.array([0.3, -0.2, 0.5, 0.01, 0.02, -0.01])),
    "five_bar_full": lambda: (five_bar_grasp(kind="point"), dict(mu=0.6), "full", np.array([0.2, -0.5, 0.01])),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_joint_stiffness_sensitivities_against_finite_differences(name):
    g, kw, coupling, f_b = CASES[name]()
    model = "ellipse"
    s = pg.slip_sensitivity(g, f_b, model=model, coupling=coupling, **kw)
    K = np.asarray(g.joint_stiffness)
    m = K.shape[0]
    mask = pg.synthesis.coupling_mask(g, coupling)
    pairs = [(i, j) for i in range(m) for j in range(i, m) if mask[i, j]]
    names = list(g.joint_names)
    rng = np.random.default_rng(0)
    for p in rng.choice(len(pairs), size=min(8, len(pairs)), replace=False):
        i, j = pairs[p]
        assert s.parameters[p] == f"K_theta[{names[i]},{names[j]}]"
        h = 1e-5 * np.abs(K).max()
        plus = pg.slip_analysis(g.with_joint_stiffness(K + h * sym(m, i, j)), f_b, model=model, **kw)
        minus = pg.slip_analysis(g.with_joint_stiffness(K - h * sym(m, i, j)), f_b, model=model, **kw)
        for measure in ("alpha", "delta_V", "delta_V_linear"):
            fd = (getattr(plus, measure) - getattr(minus, measure)) / (2 * h)
            got = getattr(s, "d_" + measure)[:, p]
            np.testing.assert_allclose(got, fd, rtol=2e-5, atol=1e-7 * max(1.0, np.abs(fd).max()))


@pytest.mark.parametrize("name", sorted(CASES))
def test_load_sensitivities_against_finite_differences(name):
    g, kw, coupling, f_b = CASES[name]()
    s = pg.slip_sensitivity(g, f_b, model="linearized", coupling="none", **kw)
    d = f_b.size
    first = s.parameters.index("f_b[fx]")
    h = 1e-6
    for c in range(d + 1):
        if c < d:
            e = np.zeros(d)
            e[c] = h
        else:
            e = h * f_b          # |f_b|: the load scaled by 1 + s
        plus = pg.slip_analysis(g, f_b + e, model="linearized", **kw)
        minus = pg.slip_analysis(g, f_b - e, model="linearized", **kw)
        smooth = ~s.nonsmooth
        for measure in ("alpha", "delta_V"):
            fd = (getattr(plus, measure) - getattr(minus, measure)) / (2 * h)
            np.testing.assert_allclose(getattr(s, "d_" + measure)[smooth, first + c], fd[smooth], rtol=1e-5,
                                       atol=1e-8 * max(1.0, np.abs(fd).max()))


def grasp_map_reference(g):
    """G from the contact maps and H, written out here (no pingrasp.friction code)."""
    cols = []
    for i, c in enumerate(g.contacts):
        A = grasp_contact_transforms(g)[i]
        Jt = A.T @ c.H.T                      # wrench in B of the transmitted components
        cols.append(Jt[[0, 1, 5]] if g.planar else Jt)
    return np.hstack(cols)


def reference_alpha_V(g, forces, mu, A, model):
    """(α, V) per contact of full contact-coordinate forces, closed forms of eqs. 4.9, 4.12, 4.3 and 4.13/4.21."""
    out_a, out_V = [], []
    for i, c in enumerate(g.contacts):
        f = forces[i]
        fl, fm, fn, mn = (f[0], 0.0, f[1], 0.0) if g.planar else (f[0], f[1], f[2], f[5])
        ft = np.hypot(fl, fm)
        if c.kind == "frictionless":
            out_a.append(0.0)
            out_V.append(0.0)
            continue
        nu = {"cone": ft, "linearized": ft + A[i] * abs(mn), "ellipse": np.hypot(ft, A[i] * mn)}[model]
        out_a.append(nu / (mu[i] * fn))
        out_V.append(nu - mu[i] * fn)
    return np.array(out_a), np.array(out_V)


@pytest.mark.parametrize("name", ["ex43_full", "allegro_intra"])
def test_internal_force_sensitivities(name):
    g, kw, coupling, f_b = CASES[name]()
    model = "ellipse"
    s = pg.slip_sensitivity(g, f_b, model=model, coupling="none", **kw)
    N = s.internal_basis
    G = grasp_map_reference(g)
    np.testing.assert_allclose(G @ N, 0, atol=1e-10 * np.abs(G).max())
    assert N.shape[1] == N.shape[0] - np.linalg.matrix_rank(G)
    a0 = pg.slip_analysis(g, f_b, model=model, **kw)
    n_c = len(g.contacts)
    d = 3 if g.planar else 6
    rows = []      # stacked transmitted index -> (contact, component in d coords)
    P = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0], [0, 0, 0, 0, -1.0, 0]])
    for i, c in enumerate(g.contacts):
        sel = (P if g.planar else np.eye(6)) @ c.H.T
        rows += [(i, int(np.argmax(np.abs(sel[:, k])))) for k in range(sel.shape[1])]
    f0 = np.array([(P if g.planar else np.eye(6)) @ c.wrench for c in g.contacts])
    delta = np.zeros((n_c, d))
    for i in range(n_c):
        delta[i, [r for (ci, r) in rows if ci == i]] = a0.delta_f[i]
    mus = [kw["mu"]] * n_c
    mm = kw["m_max"] if isinstance(kw["m_max"], list) else [kw["m_max"]] * n_c
    A = [mus[i] * f0[i, 2] / mm[i] if (c.kind == "soft" and mm[i]) else 0.0 for i, c in enumerate(g.contacts)]
    h = 1e-6
    for k in range(N.shape[1]):
        dq = np.zeros((n_c, d))
        for (i, r), v in zip(rows, N[:, k]):
            dq[i, r] += v
        ap, Vp = reference_alpha_V(g, f0 + h * dq + delta, mus, A, model)
        am, Vm = reference_alpha_V(g, f0 - h * dq + delta, mus, A, model)
        Vp -= reference_alpha_V(g, f0 + h * dq, mus, A, model)[1]       # δV = V(f₀ + δf) − V(f₀)
        Vm -= reference_alpha_V(g, f0 - h * dq, mus, A, model)[1]
        np.testing.assert_allclose(s.d_alpha_d_internal[:, k], (ap - am) / (2 * h), rtol=1e-5, atol=1e-8)
        np.testing.assert_allclose(s.d_delta_V_d_internal[:, k], (Vp - Vm) / (2 * h), rtol=1e-5, atol=1e-8)


def test_squeeze_of_example_4_2_against_rebuilt_grasps():
    # Ex. 4.2: the only internal force is the squeeze (both normal forces); f_n enters eq. 4.18 not at all
    k1, k2, fn, w = 1.3, 0.7, 3.0, 1.0
    rng = np.random.default_rng(4)
    F = rng.uniform(-0.3, 0.3, (5, 3))
    s = pg.slip_sensitivity(example_4_2(k1, k2, f_n=fn, w=w), F, model="cone", coupling="none", mu=0.6)
    assert s.internal_basis.shape[1] == 1
    p = s.parameters.index("squeeze")
    h = 1e-6
    plus = pg.slip_analysis(example_4_2(k1, k2, f_n=fn + h, w=w), F, model="cone", mu=0.6)
    minus = pg.slip_analysis(example_4_2(k1, k2, f_n=fn - h, w=w), F, model="cone", mu=0.6)
    np.testing.assert_allclose(s.d_alpha[..., p], (plus.alpha - minus.alpha) / (2 * h), rtol=1e-6)
    np.testing.assert_allclose(s.d_delta_V[..., p], (plus.delta_V - minus.delta_V) / (2 * h), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(s.d_delta_V_linear[..., p], 0.0, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# the thesis's tables, recomputed
# ---------------------------------------------------------------------------------------------

def example_4_1_groups():
    return {f"k{a}{a}": [(f"theta{3 * i + a}", f"theta{3 * i + a}") for i in range(3)] for a in (1, 2, 3)}


def alpha2_closed_form(k22, k33, f, df, mu):
    """α₂ = α₃ from eq. 4.9 with the forces of B.1 (f_l and f_m of finger 2)."""
    c = k22 + k33
    return np.hypot(df / 3, k22 * df / (np.sqrt(3) * c)) / (mu * (f + k33 * df / (3 * c)))


def alpha1_closed_form(k22, k33, f, df, mu):
    return (k22 + k33) * df / (mu * ((3 * f - 2 * df) * k33 + 3 * f * k22))     # eq. 4.10


@pytest.mark.parametrize("k", [(1.0, 2.0, 3.0), (1.0, 1.0, 1.0), (3.0, 1.0, 0.5)])
def test_table_4_1(k):
    f, df, mu = 1.0, 0.4, 0.5
    s = pg.slip_sensitivity(example_4_1(k, f=f), [-df, -df, 0, 0, 0, 0], model="cone", coupling="none", mu=mu,
                            groups=example_4_1_groups())
    r = s.recommend("alpha")
    cols = ["k11", "k22", "k33", "squeeze", "|f_b|"]
    act = {c: [str(r.actions[i, r.parameters.index(c)]) for i in range(3)] for c in cols}
    # finger 1 as printed in Table 4.1: k11 no effect, increase k22, decrease k33, increase f, decrease df
    assert [act[c][0] for c in cols] == ["—", "increase", "decrease", "increase", "decrease"]
    # the derivatives themselves, against eq. 4.10 (finger 1) and eq. 4.9 with B.1's forces (fingers 2, 3)
    h = 1e-6
    k22, k33 = k[1], k[2]
    for fun, i in ((alpha1_closed_form, 0), (alpha2_closed_form, 1), (alpha2_closed_form, 2)):
        d = {"k22": (fun(k22 + h, k33, f, df, mu) - fun(k22 - h, k33, f, df, mu)) / (2 * h),
             "k33": (fun(k22, k33 + h, f, df, mu) - fun(k22, k33 - h, f, df, mu)) / (2 * h),
             "squeeze": (fun(k22, k33, f + h, df, mu) - fun(k22, k33, f - h, df, mu)) / (2 * h),
             "|f_b|": df * (fun(k22, k33, f, df + h, mu) - fun(k22, k33, f, df - h, mu)) / (2 * h)}
        for name, want in d.items():
            assert s.d_alpha[i, s.parameters.index(name)] == pytest.approx(want, rel=1e-6)
    # fingers 2 and 3: decrease k22 and df (Table 4.1 prints "increase" for both: it contradicts eq. 4.10 too,
    # whose printed α₂ = (k22+k33)df/((3f+df)k33+3fk22) also grows with k22 and df)
    for i in (1, 2):
        assert [act[c][i] for c in cols] == ["—", "decrease", "increase", "increase", "decrease"]


def test_table_4_2():
    k1, k2, mu = 1.0, 2.0, 0.6
    g = example_4_2(k1, k2, f_n=3.0, w=1.0)
    groups = {"k_theta1": [("theta1", "theta1"), ("theta3", "theta3")],
              "k_theta2": [("theta2", "theta2"), ("theta4", "theta4")]}
    rng = np.random.default_rng(42)
    F = rng.uniform(-0.2, 0.2, (30, 3))
    s = pg.slip_sensitivity(g, F, model="cone", coupling="none", mu=mu, groups=groups)
    # eq. 4.18 differentiated: ∂δV_i/∂k_θ1 = 8μ k_θ2 df_y/(2k_θ1 + 8k_θ2)², ∂δV_i/∂k_θ2 = −8μ k_θ1 df_y/(…)²
    q = (2 * k1 + 8 * k2) ** 2
    for i in range(2):
        np.testing.assert_allclose(s.d_delta_V_linear[:, i, s.parameters.index("k_theta1")], 8 * mu * k2 * F[:, 1] / q,
                                   atol=1e-12)
        np.testing.assert_allclose(s.d_delta_V_linear[:, i, s.parameters.index("k_theta2")], -8 * mu * k1 * F[:, 1] / q,
                                   atol=1e-12)
    r = s.recommend("delta_V_linear")
    cols = ["squeeze", "f_b[fx]", "f_b[fy]", "f_b[mz]", "k_theta1", "k_theta2"]
    act = [[str(r.actions[i, r.parameters.index(c)]) for c in cols] for i in range(2)]
    # Table 4.2: f_n –, df_x dec/inc, df_y inc/inc, dm dec/inc, k_θ1 cond; k_θ2 printed dec/inc, but both
    # fingers share ∂δV/∂k_θ2 (sign of −df_y): conditional over loads of both signs
    assert act[0] == ["—", "decrease", "increase", "decrease", "conditional", "conditional"]
    assert act[1] == ["—", "increase", "increase", "increase", "conditional", "conditional"]
    # u of eq. 4.19 gives the dq columns: finger 1 dq1 inc, dq2 inc, dq3 dec; finger 2 dq1 dec, dq2 inc, dq3 inc
    u = pg.slip_analysis(g, F[0], model="cone", mu=mu).u
    assert np.sign(u).tolist() == [[-1, -1, 1], [1, -1, -1]]


def test_table_4_4():
    g = example_4_3()
    groups = {"K_theta left": [(f"theta{k}", f"theta{k}") for k in range(1, 5)],
              "K_theta right": [(f"theta{k}", f"theta{k}") for k in range(5, 9)]}
    s = pg.slip_sensitivity(g, [0.5, 0.5, 0, 0.2, 0, 0], coupling="none", mu=0.7, m_max=1.4 / 3, groups=groups)
    for measure in ("alpha", "delta_V"):
        r = s.recommend(measure)
        a = lambda i, p: str(r.actions[i, r.parameters.index(p)])   # noqa: E731
        # both fingers: increase the grasp force (Table 4.4), for α; δV of eq. 4.22 does not depend on the normal
        # forces at fixed A (the μ f_n terms cancel), so the table's "incr" for the progression measure is not
        # borne out: no effect
        want = ["increase", "increase"] if measure == "alpha" else ["—", "—"]
        assert [a(i, "squeeze") for i in (0, 1)] == want
        assert [a(i, "|f_b|") for i in (0, 1)] == ["decrease", "decrease"]
        # for the worst finger (1): soften the left finger, stiffen the right one (§4.5 and Table 4.4's K_θ column)
        assert (a(0, "K_theta left"), a(0, "K_theta right")) == ("decrease", "increase")
    top = r.best(0, top=3)
    assert len(top) == 3 and all(x[1] in ("increase", "decrease") for x in top)
    assert r.table()[0].startswith("delta_V")


def test_sensitivity_errors():
    with pytest.raises(pg.SingularConfigurationError, match="force-closure"):
        pg.slip_sensitivity(ex32_grasp(), [0, 0, 0.1, 0, 0, 0], mu=0.5)
    g = example_4_3()
    kw = dict(mu=0.7, m_max=0.5)
    with pytest.raises(pg.InvalidGraspError, match="not free in the coupling pattern"):
        pg.slip_sensitivity(g, np.ones(6), coupling="none", groups={"x": [("theta1", "theta2")]}, **kw)
    with pytest.raises(pg.InvalidGraspError, match="not a pair of joints"):
        pg.slip_sensitivity(g, np.ones(6), groups={"x": [("theta1", "nope")]}, **kw)
    s = pg.slip_sensitivity(g, np.ones(6), **kw)
    with pytest.raises(pg.InvalidGraspError, match="measure must be"):
        s.recommend("beta")


# ---------------------------------------------------------------------------------------------
# internal forces that maximise the smallest load limit
# ---------------------------------------------------------------------------------------------

def socp_reference(g, D, model, mu, m_max, budget):
    """max t over internal forces, exact cones (cvxpy), written from the definitions: forces f₀ + N c (G N = 0),
    changes δf_j = −K_p ^P_BJ K_e⁻¹ d_j (eq. 4.5), Σ f_n ≤ budget."""
    cp = pytest.importorskip("cvxpy")
    st = pg.grasp_stiffness(g)
    G = grasp_map_reference(g)
    _, sv, Vt = np.linalg.svd(G)
    N = Vt[int((sv > 1e-10 * sv.max()).sum()):].T
    f0 = np.concatenate([c.force for c in g.contacts])
    A = grasp_contact_transforms(g)
    Ht = [c.H for c in g.contacts]
    dF = []
    for d in D:
        dx = np.linalg.solve(st.K_e, d)
        full = -st.K_p @ np.concatenate([A[i] @ dx for i in range(len(g.contacts))])
        dF.append(np.concatenate([Ht[i] @ full[6 * i:6 * i + 6] for i in range(len(g.contacts))]))
    c = cp.Variable(N.shape[1])
    t = cp.Variable()
    cons = []
    offs = np.cumsum([0] + [h.shape[0] for h in Ht])
    normal_idx = []
    for i, cs in enumerate(g.contacts):
        names = {"point": ["fl", "fm", "fn"], "soft": ["fl", "fm", "fn", "mn"], "frictionless": ["fn"]}[cs.kind]
        normal_idx.append(offs[i] + names.index("fn"))
        for s_idx in range(len(D) + 1):
            f = f0 + N @ c + (0 if s_idx == 0 else t * dF[s_idx - 1])
            fi = {nm: f[offs[i] + k] for k, nm in enumerate(names)}
            if cs.kind == "frictionless":
                cons.append(fi["fn"] >= 0)
                continue
            ft = cp.norm(cp.hstack([fi["fl"], fi["fm"]]))
            a = mu * cs.wrench[2] / m_max[i] if cs.kind == "soft" else 0.0
            if cs.kind == "soft" and model == "ellipse":
                cons.append(cp.norm(cp.hstack([fi["fl"], fi["fm"], a * fi["mn"]])) <= mu * fi["fn"])
            elif cs.kind == "soft" and model == "linearized":
                cons.append(ft + a * cp.abs(fi["mn"]) <= mu * fi["fn"])
            else:
                cons.append(ft <= mu * fi["fn"])
    cons += [cp.sum(cp.hstack([(f0 + N @ c)[k] for k in normal_idx])) <= budget, t >= 0]
    prob = cp.Problem(cp.Maximize(t), cons)
    prob.solve(solver="CLARABEL")
    return float(t.value)


@pytest.mark.parametrize("model", ["linearized", "ellipse", "cone"])
def test_internal_forces_against_socp(model):
    g, kw = allegro(seed=3, kinds=("soft", "point", "point", "soft"))
    rng = np.random.default_rng(0)
    D = rng.normal(size=(12, 6))
    D /= np.linalg.norm(D, axis=1, keepdims=True)
    budget = sum(c.wrench[2] for c in g.contacts)
    ref = socp_reference(g, D, model, kw["mu"], kw["m_max"], budget)
    gaps = []
    for facets in (8, 32, 128):
        r = pg.optimize_internal_forces(g, D, model=model, facets=facets, **kw)
        assert r.status == "optimal"
        assert r.lp_magnitude <= ref * (1 + 1e-6)             # inscribed cones: a lower bound
        assert r.lp_magnitude <= r.magnitude * (1 + 1e-7)      # the exact evaluation of its forces is no worse
        assert r.magnitude <= ref * (1 + 1e-5)                 # and cannot beat the exact optimum
        assert r.magnitude >= r.baseline_magnitude * (1 - 1e-12)
        gaps.append(ref - r.lp_magnitude)
        # same resultant, within the budget
        new = np.concatenate(r.forces)
        old = np.concatenate([c.force for c in g.contacts])
        G = grasp_map_reference(g)
        np.testing.assert_allclose(G @ (new - old), 0, atol=1e-9)
        assert sum(f[2] for f in r.forces) <= budget * (1 + 1e-9)
        # the exact magnitudes are max_load of a grasp with these forces along each direction: α = 1 there
    assert gaps[0] > gaps[1] > gaps[2] >= -1e-6 * ref
    assert gaps[2] <= 2 * (1 - np.cos(np.pi / 128)) * ref + 1e-6 * ref


def test_internal_forces_bad_input():
    g = example_4_3()
    D = np.eye(6)[:2]
    kw = dict(mu=0.7, m_max=0.5)
    with pytest.raises(pg.InvalidGraspError, match="facets"):
        pg.optimize_internal_forces(g, D, facets=3, **kw)
    with pytest.raises(pg.InvalidGraspError, match="budget must be a positive"):
        pg.optimize_internal_forces(g, D, budget=-1, **kw)
    with pytest.raises(pg.InvalidGraspError, match="budget_norm"):
        pg.optimize_internal_forces(g, D, budget_norm="L2", **kw)
    r = pg.optimize_internal_forces(g, D, budget=0.5, **kw)      # cannot hold the 2 N weight with 0.5 N squeeze
    assert r.status == "infeasible" and "budget" in r.message
