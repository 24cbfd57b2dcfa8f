"""URDF ``<transmission>`` elements (the ROS transmission format), read with lxml (yourdfpy drops them).

A transmission relates actuator positions z to joint positions q. pingrasp uses the linear part of the map,
the ratios ∂q_j/∂z_a (docs/actuation.md §3), for the types whose map is known:

* ``SimpleTransmission`` (ROS ``transmission_interface``, ``pr2_mechanism_model``): q = z / n_a + q_off;
* ``DifferentialTransmission``: q_1 = (z_1/n_a1 + z_2/n_a2) / (2 n_j1), q_2 = (z_1/n_a1 − z_2/n_a2) / (2 n_j2);
* ``FourBarLinkageTransmission``: q_1 = z_1 / (n_j1 n_a1), q_2 = (z_2/n_a2 − z_1/(n_j1 n_a1)) / n_j2;
* PAL's ``Hey5Reducer`` (TIAGo's Hey5 hand): q = n_a z — PAL's reduction multiplies (the joint ranges of
  tiago.urdf only fit that reading); its dead bands and saturations are not modelled (the linear map holds
  where every coupled joint moves).

An actuator named in several transmissions is one actuator (the Hey5 drives five or seven joints per motor).
Other types (``PR2GripperTransmission``, custom plugins) are read but not used; a hand whose transmissions
couple its joints is loaded with independent joints and a :class:`~pingrasp.errors.URDFWarning`
(:func:`unused_transmissions`) until an :class:`~pingrasp.actuation.Actuation` uses them.

Both XML layouts are read: ``<type>`` as an element (ROS 1) or an attribute (old PR2 files), ``<plugin>``
(ros2_control), ``<mechanicalReduction>`` (or ``mechanical_reduction``) under ``<actuator>``, ``<joint>`` or
the transmission itself, ``<offset>`` and ``<role>`` under ``<joint>``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import URDFError

__all__ = ["Transmission", "read_transmissions", "unused_transmissions", "coupled_actuators"]

_SUPPORTED = ("SimpleTransmission", "DifferentialTransmission", "FourBarLinkageTransmission", "Hey5Reducer")


@dataclass(frozen=True)
class Transmission:
    """One ``<transmission>`` element.

    Attributes
    ----------
    name, type : str
    joints : tuple of str
        In role order (``joint1``, ``joint2``), else file order.
    joint_reductions, joint_offsets : tuple of float
    actuators : tuple of str
    actuator_reductions : tuple of float
    """

    name: str
    type: str
    joints: tuple
    joint_reductions: tuple
    joint_offsets: tuple
    actuators: tuple
    actuator_reductions: tuple

    @property
    def kind(self) -> str | None:
        """The supported type this is (the part after the last '/'), or None."""
        tail = self.type.rsplit("/", 1)[-1]
        return tail if tail in _SUPPORTED else None

    def ratios(self) -> dict | None:
        """∂q_j/∂z_a as {(joint, actuator): ratio}, or None for a type pingrasp does not read (or a malformed
        one: the wrong number of joints or actuators).

        Examples
        --------
        >>> t = Transmission("d", "transmission_interface/DifferentialTransmission", ("a", "b"), (1.0, 2.0),
        ...                  (0.0, 0.0), ("m1", "m2"), (10.0, 10.0))
        >>> t.ratios()[("b", "m2")]
        -0.025
        """
        kind, nj, na = self.kind, len(self.joints), len(self.actuators)
        jr, ar = self.joint_reductions, self.actuator_reductions
        j, a = self.joints, self.actuators
        if kind in ("SimpleTransmission", "Hey5Reducer") and nj == 1 and na == 1:
            r = 1.0 / ar[0] if kind == "SimpleTransmission" else ar[0]
            return {(j[0], a[0]): r}
        if kind == "DifferentialTransmission" and nj == 2 and na == 2:
            return {(j[0], a[0]): 1 / (2 * jr[0] * ar[0]), (j[0], a[1]): 1 / (2 * jr[0] * ar[1]),
                    (j[1], a[0]): 1 / (2 * jr[1] * ar[0]), (j[1], a[1]): -1 / (2 * jr[1] * ar[1])}
        if kind == "FourBarLinkageTransmission" and nj == 2 and na == 2:
            return {(j[0], a[0]): 1 / (jr[0] * ar[0]), (j[1], a[0]): -1 / (jr[1] * jr[0] * ar[0]),
                    (j[1], a[1]): 1 / (jr[1] * ar[1])}
        return None


def _text_number(el, tags, default: float, what: str, path: Path) -> float:
    for tag in tags:
        child = el.find(tag)
        if child is not None and child.text is not None:
            try:
                val = float(child.text)
            except ValueError:
                raise URDFError(f"{path.name}: {what} must be a number, got {child.text!r}") from None
            if not math.isfinite(val) or (tag != "offset" and val == 0.0):
                raise URDFError(f"{path.name}: {what} must be a finite{'' if tag == 'offset' else ', non-zero'} "
                                f"number, got {child.text!r}")
            return val
    return default


def _role_order(elements):
    roles = [(e.findtext("role") or "").strip() for e in elements]
    if all(roles) and len(set(roles)) == len(roles):
        return [e for _, e in sorted(zip(roles, elements), key=lambda p: p[0])]
    return list(elements)


def read_transmissions(root, path: Path) -> tuple:
    """The ``<transmission>`` elements of a parsed URDF (an lxml root), as :class:`Transmission` records
    (also those inside ``<ros2_control>``). Raises :class:`URDFError` for unreadable numbers."""
    out = []
    RED = ("mechanicalReduction", "mechanical_reduction")
    for k, t in enumerate(list(root.iter("transmission"))):
        name = t.get("name") or f"transmission{k}"
        ttype = (t.get("type") or t.findtext("type") or t.findtext("plugin") or "").strip()
        top = _text_number(t, RED, 1.0, f"the mechanical reduction of transmission {name!r}", path)
        joints = _role_order(t.findall("joint"))
        acts = _role_order(t.findall("actuator"))
        jr = tuple(_text_number(e, RED, 1.0, f"a joint reduction of transmission {name!r}", path) for e in joints)
        jo = tuple(_text_number(e, ("offset",), 0.0, f"a joint offset of transmission {name!r}", path) for e in joints)
        ar = tuple(_text_number(e, RED, top, f"an actuator reduction of transmission {name!r}", path) for e in acts)
        out.append(Transmission(name, ttype, tuple(e.get("name") for e in joints), jr, jo,
                                tuple(e.get("name") for e in acts), ar))
    return tuple(out)


def coupled_actuators(transmissions, joints) -> dict[str, list[str]]:
    """Actuator -> the given joints it drives, for the actuators that couple them: one driving two or more of
    the joints, or sharing a joint with another actuator (from every transmission, read or not)."""
    joints = set(joints)
    drives: dict[str, list[str]] = {}
    for t in transmissions:
        for a in t.actuators:
            for j in t.joints:
                if j in joints and j not in drives.setdefault(a, []):
                    drives[a].append(j)
    per_joint: dict[str, int] = {}
    for js in drives.values():
        for j in js:
            per_joint[j] = per_joint.get(j, 0) + 1
    return {a: js for a, js in drives.items() if len(js) >= 2 or any(per_joint[j] > 1 for j in js)}


def unused_transmissions(transmissions, urdf_joints, hand_joints) -> list[str]:
    """Messages about transmissions a hand loaded without an actuation model does not use: joints the URDF does
    not have, and actuators coupling the hand's (actuated) joints ``hand_joints``.

    Examples
    --------
    >>> t = Transmission("t", "x/SimpleTransmission", ("j1",), (1.0,), (0.0,), ("m",), (1.0,))
    >>> t2 = Transmission("t2", "x/SimpleTransmission", ("j2",), (1.0,), (0.0,), ("m",), (2.0,))
    >>> unused_transmissions([t, t2], {"j1", "j2"}, ["j1", "j2"])[0][:46]
    'transmissions couple the joints to 1 actuators'
    """
    out = []
    missing = sorted({j for t in transmissions for j in t.joints if j not in urdf_joints})
    if missing:
        out.append(f"transmissions name joints the URDF does not have ({', '.join(missing[:5])}"
                   f"{', ...' if len(missing) > 5 else ''}); they are ignored")
    coupled = coupled_actuators(transmissions, hand_joints)
    if coupled:
        listed = "; ".join(f"{a}: {', '.join(js[:4])}{', ...' if len(js) > 4 else ''}" for a, js in
                           list(coupled.items())[:4])
        out.append(f"transmissions couple the joints to {len(coupled)} actuators ({listed}); the hand is modelled "
                   "with an independent servo per joint: pass pingrasp.Actuation.from_transmissions(hand, "
                   "actuator_stiffness) to the grasp (pingrasp.ActuatedGrasp) to drive the joints through them")
    return out
