"""Mimic joints: a URDF ``<mimic joint=L multiplier=m offset=b>`` follower moves as q_f = m·q_L + b.

Followers are not actuated (no servo, no entry in K_θ): a frame whose chain holds a follower depends on the
follower's leader, whose column of ∂q/∂θ gains m at the follower's row (so J_θ's column of L gains m × the
follower's column). Chains of mimics are composed down to the root leader:
q_f = m₁(m₂ q_L + b₂) + b₁ = m₁m₂ q_L + (m₁b₂ + b₁). Mimic tags on fixed joints have no effect and are ignored;
a tag naming a joint that is not a movable joint of the hand leaves the follower actuated, with a
:class:`~pingrasp.errors.URDFWarning`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..errors import URDFError, URDFWarning

__all__ = ["MimicCoupling", "compose_mimic"]


@dataclass(frozen=True)
class MimicCoupling:
    """The composed mimic relations of a hand, as arrays over tangent indices (read-only).

    ``values[follower_v] = multiplier * values[leader_v] + offset``.

    Examples
    --------
    >>> c = MimicCoupling.from_relations({"b": ("a", 2.0, 0.1)}, {"a": 0, "b": 1})
    >>> c.apply(np.array([[0.5, 0.0]])).tolist()
    [[0.5, 1.1]]
    """

    followers: tuple
    leaders: tuple
    follower_v: np.ndarray
    leader_v: np.ndarray
    multiplier: np.ndarray
    offset: np.ndarray

    @classmethod
    def from_relations(cls, relations: Mapping, index_v: Mapping) -> "MimicCoupling":
        """From composed relations follower -> (root leader, m, b) and joint name -> tangent index."""
        names = tuple(relations)
        arrays = [np.array([index_v[f] for f in names], dtype=int),
                  np.array([index_v[relations[f][0]] for f in names], dtype=int),
                  np.array([relations[f][1] for f in names], dtype=float),
                  np.array([relations[f][2] for f in names], dtype=float)]
        for a in arrays:
            a.flags.writeable = False
        return cls(names, tuple(relations[f][0] for f in names), *arrays)

    def __bool__(self) -> bool:
        return bool(self.followers)

    def apply(self, values: np.ndarray) -> np.ndarray:
        """Set the followers of tangent values (…, nv) from their leaders (in place; returned)."""
        if self.followers:
            values[..., self.follower_v] = self.multiplier * values[..., self.leader_v] + self.offset
        return values

    def leader_of(self, joint: str) -> str | None:
        """The root leader of a follower joint, or None if ``joint`` follows nothing."""
        try:
            return self.leaders[self.followers.index(joint)]
        except ValueError:
            return None


def compose_mimic(tags: Mapping, movable: set, hand_name: str) -> dict:
    """Follower -> (root leader, multiplier, offset) from the URDF's tags follower -> (leader, m, b).

    Tags whose follower is not movable are dropped; tags naming a leader that is not a movable joint warn and
    leave the follower actuated; cycles of mimics are an error.

    Examples
    --------
    >>> compose_mimic({"c": ("b", 2.0, 0.0), "b": ("a", 3.0, 1.0)}, {"a", "b", "c"}, "h")
    {'c': ('a', 6.0, 2.0), 'b': ('a', 3.0, 1.0)}
    """
    direct = {}
    for follower, (leader, m, b) in tags.items():
        if follower not in movable:
            continue
        if leader not in movable:
            warnings.warn(f"{hand_name}: joint {follower!r} mimics {leader!r}, which is not a movable joint of the "
                          f"hand; {follower!r} is treated as an actuated joint", URDFWarning, stacklevel=4)
            continue
        if leader == follower:
            raise URDFError(f"{hand_name}: joint {follower!r} mimics itself")
        direct[follower] = (leader, float(m), float(b))
    out = {}
    for follower in direct:
        leader, m, b = direct[follower]
        seen = {follower}
        while leader in direct:
            if leader in seen:
                raise URDFError(f"{hand_name}: the mimic tags form a cycle through joint {leader!r}")
            seen.add(leader)
            leader2, m2, b2 = direct[leader]
            leader, m, b = leader2, m * m2, m * b2 + b
        out[follower] = (leader, m, b)
    return out
