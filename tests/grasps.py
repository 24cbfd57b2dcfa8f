"""Grasp builders shared by the tests and benchmarks (seeded, deterministic)."""

from __future__ import annotations

import math
import tempfile
import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np

import pingrasp as pg

KINDS = ("frictionless", "point", "soft", "complete")
_NFORCE = {"frictionless": 1, "point": 3, "soft": 4, "complete": 6}


@lru_cache(maxsize=None)
def hand(name: str) -> pg.Hand:
    return pg.Hand.load(name)


@lru_cache(maxsize=None)
def ex32_hand(r: float, L: float = 1.0) -> pg.Hand:
    from fixtures.ex32 import ex32_urdf

    path = Path(tempfile.mkdtemp(prefix="pingrasp-ex32-")) / "ex32.urdf"
    path.write_text(ex32_urdf(r, L))
    return pg.Hand.from_urdf(path)


def ex32_grasp(r=0.5, k=(3.0, 2.0, 1.0), f_n=0.2, L=1.0, kind="point") -> pg.Grasp:
    """Example 3.2: two fingers squeezing a block of half width r with normal force f_n each."""
    h = ex32_hand(r, L)
    force = {"point": [0, 0, f_n], "frictionless": [f_n]}[kind]
    contacts = [pg.Contact(finger="f1", kind=kind, point=[-r, 0, 0], normal=[1, 0, 0], tangent=[0, -1, 0], force=force),
                pg.Contact(finger="f2", kind=kind, point=[r, 0, 0], normal=[-1, 0, 0], tangent=[0, -1, 0], force=force)]
    return pg.Grasp(h, None, np.eye(4), contacts, np.diag(list(k) * 2))


def jpl_rivet_grasp(kind="complete", preload=0.0, compliance=True, coupled=True) -> pg.Grasp:
    """Example 3.1: f1 and thumb pinch a rivet whose tip B is at (0, 0, 0.07) (urdf/README.md)."""
    h = hand("jpl")
    Cs = None
    if compliance:
        # A.4.1's C_s1 (×1e-4), in the thesis's contact axes; SPEC axes flip m and n (and ω_m, ω_n)
        C = 1e-4 * np.array([[1.02, 0, -0.14, 0, -11.1, 0], [0, 1.71, 0, 9.21, 0, 5.32], [-0.14, 0, 0.184, 0, 2.64, 0],
                             [0, 9.21, 0, 856, 0, 34.6], [-11.1, 0, 2.64, 0, 1008, 0], [0, 5.32, 0, 34.6, 0, 520]])
        F = np.diag([1, -1, -1, 1, -1, -1.0])
        Cs = F @ C @ F
    n = _NFORCE[kind]
    force = np.zeros(n)
    force[{1: 0, 3: 2, 4: 2, 6: 2}[n]] = preload
    contacts = [pg.Contact(finger="f1", kind=kind, point=[0, -0.015, 0.1], normal=[0, 1, 0], tangent=[0, 0, 1],
                           force=force, mu=0.7, structural_compliance=Cs),
                pg.Contact(finger="thumb", kind=kind, point=[0, 0.015, 0.1], normal=[0, -1, 0], tangent=[0, 0, 1],
                           force=force, mu=0.7, structural_compliance=Cs)]
    K = np.array([[10, 0, 0, -1, 0, 0], [0, 5.65, 0, 0, -1.5, 0], [0, 0, 3.66, 0, 0, -1.1],
                  [-1, 0, 0, 10, 0, 0], [0, -1.5, 0, 0, 5.65, 0], [0, 0, -1.1, 0, 0, 3.66]])
    if not coupled:
        K = np.diag(np.diag(K))
    X = np.eye(4)
    X[:3, 3] = [0, 0, 0.07]
    return pg.Grasp(h, None, X, contacts, K)


def _random_spd(rng, m, coupling):
    d = rng.uniform(0.5, 2.0, m)
    if coupling == "none":
        return np.diag(d)
    A = rng.normal(size=(m, m)) * 0.3
    K = A @ A.T + np.diag(d)
    return K


def allegro_grasp(seed=0, kinds=("soft", "point", "frictionless", "soft"), preload=1.0, compliance="mixed",
                  coupling="full", fingers=("index", "middle", "ring", "thumb")) -> pg.Grasp:
    """A seeded random fingertip grasp of the right Allegro hand around the fingertips' centroid."""
    rng = np.random.default_rng(seed)
    h = hand("allegro_right_hand")
    q = {n: rng.uniform(0.25, 0.9) for n in h.actuated_joint_names}
    q["joint_12.0"] = rng.uniform(1.0, 1.3)
    kin = h.kinematics(q)
    tips = {f: kin.data.oMf[h.model.getFrameId(h.fingers[f])].translation.copy() for f in fingers}
    center = np.mean(list(tips.values()), axis=0)
    X = np.eye(4)
    X[:3, 3] = center + rng.normal(scale=0.005, size=3)
    contacts = []
    for (f, p), kind in zip(tips.items(), kinds):
        n = _NFORCE[kind]
        force = rng.normal(scale=0.1 * preload, size=n)
        force[{1: 0, 3: 2, 4: 2, 6: 2}[n]] = preload * rng.uniform(0.5, 1.5)
        if kind == "complete" or compliance == "all" or (compliance == "mixed" and rng.uniform() < 0.5):
            C = np.diag(np.r_[rng.uniform(1e-4, 1e-3, 3), rng.uniform(1e-2, 1e-1, 3)])
        else:
            C = None
        contacts.append(pg.Contact(finger=f, kind=kind, normal=center - p + rng.normal(scale=0.01, size=3),
                                   force=force, structural_compliance=C))
    m = len({j for f in fingers for j in h.joint_names(f)})
    return pg.Grasp(h, q, X, contacts, _random_spd(rng, m, coupling))


def balanced_allegro_grasp(seed=0) -> pg.Grasp:
    """A seeded Allegro fingertip grasp that raises no GraspWarning: joints inside their URDF limits, the fingertips'
    soft contacts (μ = 0.8, two with pad compliance) pressing towards their centroid with internal forces that balance
    (the 1 N normal preloads projected on the null space of the grasp map) and stay inside their cones."""
    rng = np.random.default_rng(seed)
    h = hand("allegro_right_hand")
    fingers = ("index", "middle", "ring", "thumb")
    q = {n: rng.uniform(0.25, 0.9) for n in h.actuated_joint_names}
    for n in ("joint_0.0", "joint_4.0", "joint_8.0"):   # the abductions: inside their ±0.47 rad
        q[n] = rng.uniform(-0.2, 0.2)
    q["joint_12.0"] = rng.uniform(1.0, 1.3)
    kin = h.kinematics(q)
    tips = [kin.data.oMf[h.model.getFrameId(h.fingers[f])].translation.copy() for f in fingers]
    center = np.mean(tips, axis=0)
    X = np.eye(4)
    X[:3, 3] = center
    pad = np.diag([2e-4, 2e-4, 5e-4, 2e-2, 2e-2, 5e-2])
    K = _random_spd(rng, 16, "full")

    def contacts(forces):
        return [pg.Contact(finger=f, kind="soft", mu=0.8, normal=center - p, force=forces[i],
                           structural_compliance=pad if i % 2 == 0 else None)
                for i, (f, p) in enumerate(zip(fingers, tips))]

    f0 = np.tile([0.0, 0.0, 1.0, 0.0], 4)
    with warnings.catch_warnings():   # f0 does not balance: the grasp map D is all this grasp is for
        warnings.simplefilter("ignore", pg.GraspWarning)
        D = pg.Grasp(h, q, X, contacts(f0.reshape(4, 4)), K).contact_matrices.D
    f = f0 - D @ np.linalg.lstsq(D, f0, rcond=None)[0]   # Dᵀ f = 0: the resultant vanishes
    return pg.Grasp(h, q, X, contacts(f.reshape(4, 4)), K)


def grasp_inputs(g: pg.Grasp) -> tuple:
    """(hand, q over hand.actuated_joint_names, 4×4 object pose, contacts, K_θ): what pg.Grasp takes to build ``g``
    again."""
    hand = g.hand
    q = hand.values_from_configuration(g.q)[hand.actuated_v]
    return hand, q, np.array(g.object_pose.homogeneous), [s.contact for s in g.contacts], np.array(g.joint_stiffness)


def locked_allegro_grasp() -> pg.Grasp:
    """An Allegro grasp whose index finger has a rigid complete contact: 6 rigid rows on its 4 joints, kinematically
    locked (docs/exact-stiffness.md §11; grasp_stiffness raises SingularConfigurationError naming finger 'index')."""
    g0 = allegro_grasp(0, kinds=("point",) * 4, compliance="none")
    contacts = [pg.Contact(finger="index", kind="complete", normal=g0.contacts[0].X_OP.rotation[:, 2])]
    return pg.Grasp(g0.hand, g0.joint_values, g0.object_pose, contacts + [s.contact for s in g0.contacts[1:]],
                    g0.joint_stiffness)


def five_bar_grasp(kind="point", preload=1.0, compliance=True, seed=0) -> pg.Grasp:
    """Both five-bar fingers pressing on a block between their fingertips (planar)."""
    rng = np.random.default_rng(seed)
    h = hand("five_bar")
    q = {"left_theta1": math.radians(90 + rng.uniform(-5, 5)), "left_theta2": math.radians(45 + rng.uniform(-5, 5)),
         "right_theta1": math.radians(90 + rng.uniform(-5, 5)), "right_theta2": math.radians(45 + rng.uniform(-5, 5))}
    kin = h.kinematics(q)
    pl = kin.data.oMf[h.model.getFrameId("left_fingertip")].translation[:2]
    pr = kin.data.oMf[h.model.getFrameId("right_fingertip")].translation[:2]
    X = np.eye(4)
    X[:2, 3] = 0.5 * (pl + pr)
    n_c = {"frictionless": 1, "point": 2, "soft": 3, "complete": 3}[kind]
    contacts = []
    for f, p, sgn in (("left", pl, 1.0), ("right", pr, -1.0)):
        force = np.zeros(n_c)
        force[0 if n_c == 1 else 1] = preload
        if n_c > 1:
            force[0] = 0.1 * preload * rng.normal()
        C = np.diag(rng.uniform(1e-4, 1e-3, 3)) if compliance or kind in ("soft", "complete") else None
        contacts.append(pg.Contact(finger=f, kind=kind, point=p, normal=[sgn, 0.1 * rng.normal()], force=force,
                                   structural_compliance=C))
    return pg.Grasp(h, q, X, contacts, _random_spd(rng, 4, "full"))
