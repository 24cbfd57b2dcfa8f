"""The card experiment of thesis §6.5 simulated with :func:`planar_sliding`, and the plot of Fig. 6.7.

Two soft fingers (ellipse limit surfaces) slide a card on a smooth table: finger 1 moves along +y, finger 2
along −y, both at v = travel/duration; the card turns clockwise about its centre (Ex. 6.3). The thesis gives,
per case, the distance 2r between the contact centroids, the fingertip travel, its duration, the rotation
Δφ1 of the fingertip link and the card's measured turn; the ratio λ cot ψ = v_slip/ω_slip follows from them
(§6.5) and, with m = r f (Ex. 6.3) on the ellipse, λ = √(r λ cot ψ). The simulation integrates the card pose
(midpoint rule) under the least-dissipation twist at each step, the contacts moving on the card as the
fingers slide, and tracks two fiducials fixed on the card (30 mm apart, their midpoint 40 mm from the
contacts' midpoint). Fig. 6.7 itself (the vision data) is missing from the thesis text; the geometry of the
fiducials (spaced parallel to the contact line, offset perpendicular to it) is our assumption.

Regenerate the figure with ``python -m pingrasp.sliding.multi_plot docs/planar-sliding-fig-6-7.png``.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidGraspError
from ..results import Result

__all__ = ["CARD_CASES", "CardTrajectory", "card_experiment", "plot_fig_6_7"]

#: §6.5's data: 2r (m), fingertip travel (m), duration (s), Δφ1 (rad), measured card turn (rad, clockwise)
CARD_CASES = {
    "I": {"two_r": 0.029, "travel": 8.0e-3, "duration": 1.7, "dphi1": 0.036, "turn": 0.28},
    "II": {"two_r": 0.143, "travel": 8.2e-3, "duration": 2.6, "dphi1": 0.037, "turn": 0.105},
}


@dataclass(frozen=True, eq=False)
class CardTrajectory(Result):
    """A simulated §6.5 run: times (N,), card poses (N, 3) (x, y, θ of the card's initial contact midpoint),
    fiducials (N, 2, 2), contacts (N, 2, 2) in world (m), omega (N,) the card's rate (rad/s), and the
    case's λ cot ψ (m), λ (m) and the rate of eq. 6.43 (rad/s)."""

    case: str
    times: np.ndarray
    poses: np.ndarray
    fiducials: np.ndarray
    contacts: np.ndarray
    omega: np.ndarray
    lam_cot_psi: float
    lam: float
    omega_6_43: float
    finger_rotation: bool


def card_experiment(case: str = "I", steps: int = 100, finger_rotation: bool = False) -> CardTrajectory:
    """Simulate §6.5's case "I" or "II" with :func:`planar_sliding` (see the module docstring).

    ``finger_rotation=True`` adds the fingertips' measured rotation Δφ1/Δt (counter-clockwise) to their
    twists; the thesis's prediction (eq. 6.43) leaves it out.

    Examples
    --------
    >>> tr = card_experiment("I", steps=4)
    >>> round(tr.lam_cot_psi, 5), round(tr.omega_6_43, 4), round(float(tr.omega[0]), 4)
    (0.01247, -0.1745, -0.1745)
    """
    from .planar import planar_sliding
    from ..friction import limit_surface

    if case not in CARD_CASES:
        raise InvalidGraspError(f"case must be one of {sorted(CARD_CASES)}, got {case!r}")
    if not (isinstance(steps, (int, np.integer)) and steps >= 1):
        raise InvalidGraspError(f"steps must be a positive integer, got {steps!r}")
    c = CARD_CASES[case]
    r, T = c["two_r"] / 2, c["duration"]
    v = c["travel"] / T
    om_meas = -c["turn"] / T
    k = (v + r * om_meas) / (-om_meas + c["dphi1"] / T)          # λ cot ψ = v_slip / ω_slip (§6.5)
    lam = math.sqrt(r * k)
    surfaces = [limit_surface("ellipse", mu=1.0, f_n=1.0, m_max=lam)] * 2
    w_f = c["dphi1"] / T if finger_rotation else 0.0
    twists = np.array([[0.0, v, w_f], [0.0, -v, w_f]])
    start = np.array([[-r, 0.0], [r, 0.0]])
    fid_card = np.array([[-0.015, 0.040], [0.015, 0.040]])        # in the card frame (origin: contact midpoint)
    times = np.linspace(0.0, T, steps + 1)
    poses = np.zeros((steps + 1, 3))
    omega = np.zeros(steps + 1)

    def rate(t: float, pose: np.ndarray) -> np.ndarray:
        tw = planar_sliding(start + twists[:, :2] * t, twists, surfaces).twist
        x, y, _ = pose
        return np.array([tw[0] - tw[2] * y, tw[1] + tw[2] * x, tw[2]])   # velocity of the card's origin

    for j in range(steps):
        h = times[j + 1] - times[j]
        k1 = rate(times[j], poses[j])
        omega[j] = k1[2]
        poses[j + 1] = poses[j] + h * rate(times[j] + h / 2, poses[j] + h / 2 * k1)
    omega[-1] = rate(times[-1], poses[-1])[2]
    cth, sth = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    R = np.stack([np.stack([cth, -sth], -1), np.stack([sth, cth], -1)], -2)
    fid = poses[:, None, :2] + np.einsum("nij,kj->nki", R, fid_card)
    contacts = start[None] + twists[None, :, :2] * times[:, None, None]
    return CardTrajectory(case=case, times=times, poses=poses, fiducials=fid, contacts=contacts, omega=omega,
                          lam_cot_psi=float(k), lam=float(lam), omega_6_43=float(-v / (r + k)),
                          finger_rotation=bool(finger_rotation))


def plot_fig_6_7(path=None, steps: int = 40):
    """Fig. 6.7: the loci of the two fiducials for cases I and II (mm), as predicted by least dissipation
    with and without the fingertips' measured rotation. Returns the matplotlib Figure; saves it if ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.8))
    for ax, case in zip(axes, ("I", "II")):
        for rot, style, colours in ((False, "-", ("C0", "C1")), (True, "--", ("C2", "C3"))):
            tr = card_experiment(case, steps=steps, finger_rotation=rot)
            turn = -math.degrees(tr.poses[-1, 2])
            label = (f"{'with' if rot else 'without'} fingertip rotation: turn {turn:.1f}°")
            for k, colour in enumerate(colours):
                f = tr.fiducials[:, k] * 1e3
                ax.plot(f[:, 0], f[:, 1], style, color=colour, label=label if k == 0 else None)
                ax.plot(*f[0], "o", color=colour, ms=4)
            if not rot:
                for k in range(2):
                    ax.plot(*(tr.contacts[:, k] * 1e3).T, ":", color="0.4", lw=1)
        c = CARD_CASES[case]
        ax.set_title(f"case {case}: 2r = {c['two_r'] * 1e3:.0f} mm, measured turn {math.degrees(c['turn']):.0f}°, "
                     f"λcotψ = {tr.lam_cot_psi * 1e3:.2f} mm", fontsize=9)
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower left")
    fig.suptitle("Fig. 6.7 (simulated): loci of the card's fiducials; dotted: the fingers' paths", fontsize=10)
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig


if __name__ == "__main__":          # pragma: no cover - the figure script
    out = sys.argv[1] if len(sys.argv) > 1 else "docs/planar-sliding-fig-6-7.png"
    plot_fig_6_7(out)
    print(f"wrote {out}")
