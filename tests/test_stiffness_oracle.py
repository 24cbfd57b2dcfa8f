"""The analytic K_e against the numerical energy-Hessian oracle (SPEC §2 "Oracle").

The oracle (tests/oracle.py) minimises the grasp potential over the joints with only forward
kinematics and first-order Jacobians, and differences the envelope gradient; it shares no code
with pingrasp's second-order formulas. Errors are measured on S K Sᵀ (r_c = 5 cm for hands).
"""

import numpy as np
import pytest

import pingrasp as pg
from grasps import KINDS, allegro_grasp, ex32_grasp, five_bar_grasp, jpl_rivet_grasp
from oracle import oracle_stiffness

TOL = 1e-5  # SPEC: agreement to ~1e-5 relative; measured agreement is 1e-12 .. 1e-9


def _check(g, r_c=0.05):
    s = pg.grasp_stiffness(g)
    Ko = oracle_stiffness(g, directions=[0, 1, 5] if g.planar else None)
    err = np.abs(pg.scaled(s.K_e - Ko, r_c)).max()
    scale = np.abs(pg.scaled(Ko, r_c)).max()
    assert err <= TOL * scale, f"K_e differs from the oracle by {err / scale:.2e} relative"
    # K_J itself, where it is not negligible, to a looser bound relative to its own size
    kj = np.abs(pg.scaled(s.K_J, r_c)).max()
    if kj > 1e-6 * scale:
        assert err <= 1e-4 * kj + 1e-9 * scale
    assert np.allclose(s.K_e, s.K_e.T, atol=1e-12 * scale)
    return s


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("compliance", ["none", "mixed", "all"])
def test_allegro_random_grasps(seed, compliance):
    rng = np.random.default_rng(seed)
    kinds = tuple(rng.choice(["frictionless", "point", "soft"], 4))
    coupling = ["none", "full"][seed % 2]
    if compliance == "all":
        kinds = kinds[:3] + ("complete",)
    _check(allegro_grasp(seed, kinds=kinds, compliance=compliance, coupling=coupling, preload=1.0 + seed))


@pytest.mark.parametrize("kind", KINDS)
def test_allegro_every_contact_kind(kind):
    _check(allegro_grasp(7, kinds=(kind,) * 4, compliance="all" if kind == "complete" else "mixed"))


def test_allegro_zero_preload_gives_kb():
    g = allegro_grasp(3, preload=0.0)
    s = _check(g)
    assert np.abs(s.K_J).max() <= 1e-12 * np.abs(s.K_b).max()


def test_allegro_three_fingers_redundant():
    # point contacts on 4-joint fingers: redundant joints are minimised out, K_J depends on K_θ
    g = allegro_grasp(5, kinds=("point", "point", "frictionless"), fingers=("index", "middle", "thumb"),
                      compliance="none", preload=2.0)
    s1 = _check(g)
    s2 = pg.grasp_stiffness(g.with_joint_stiffness(2 * np.asarray(g.joint_stiffness)))
    assert not np.allclose(s2.K_J, s1.K_J, rtol=1e-3)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("preload", [0.0, 2.0])
def test_jpl_rivet(kind, preload):
    _check(jpl_rivet_grasp(kind=kind, preload=preload, compliance=True, coupled=preload > 0))


def test_jpl_rigid_point_contacts_square_case():
    # 3 joints, 3 rigid rows per finger: K_J independent of K_θ and linear in the force (docs/exact-stiffness.md eq. 4.2)
    g = jpl_rivet_grasp(kind="point", preload=1.0, compliance=False)
    s = _check(g)
    s2 = pg.grasp_stiffness(g.with_joint_stiffness(3 * np.asarray(g.joint_stiffness)))
    assert s2.K_J == pytest.approx(s.K_J, rel=1e-9, abs=1e-9 * np.abs(s.K_J).max())
    s3 = pg.grasp_stiffness(jpl_rivet_grasp(kind="point", preload=2.0, compliance=False))
    assert s3.K_J == pytest.approx(2 * s.K_J, abs=1e-9 * np.abs(s.K_J).max())


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("compliance", [False, True])
def test_five_bar_closed_loops(kind, compliance):
    if kind in ("soft", "complete") and not compliance:
        pytest.skip("3 rigid planar rows on a 2-joint finger lock it (tested in test_errors)")
    g = five_bar_grasp(kind=kind, compliance=compliance, seed=KINDS.index(kind))
    assert g.planar
    s = _check(g)
    assert s.K_e.shape == (3, 3) and s.K_p.shape == (6, 6)


@pytest.mark.parametrize("L", [1.0, 0.5])
def test_ex32_against_oracle(L):
    _check(ex32_grasp(r=0.5, k=(3, 2, 1), f_n=0.2, L=L), r_c=1.0)


def test_batch_matches_single_calls():
    g = allegro_grasp(2)
    rng = np.random.default_rng(0)
    Ks = []
    for _ in range(5):
        A = rng.normal(size=(16, 16)) * 0.2
        Ks.append(A @ A.T + np.eye(16))
    batch = pg.batch_grasp_stiffness(g, np.array(Ks))
    for K, Kb in zip(Ks, batch):
        assert Kb == pytest.approx(pg.grasp_stiffness(g, joint_stiffness=K).K_e, rel=1e-10, abs=1e-8)


def test_kb_alone_skips_second_order_and_matches():
    g = jpl_rivet_grasp(kind="soft", preload=1.0)
    s, s0 = pg.grasp_stiffness(g), pg.grasp_stiffness(g, geometric=False)
    assert s0.K_b == pytest.approx(s.K_b) and s0.K_e == pytest.approx(s0.K_b)
    assert np.all(s0.K_J == 0)


def test_joint_motion_is_the_derivative_of_the_minimiser():
    """joint_motion = ∂θ*/∂δx: first-order K_b path and the K_e path agree at zero preload."""
    g = allegro_grasp(4, preload=0.0)
    s, s0 = pg.grasp_stiffness(g), pg.grasp_stiffness(g, geometric=False)
    assert s.joint_motion == pytest.approx(s0.joint_motion, rel=1e-8, abs=1e-10)
