"""Where hands come from: the URDFs bundled with pingrasp and the example-robot-data package.

example-robot-data is a cmeel wheel with no Python module: its files live under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots`` and are found through the distribution's
metadata, with no hard-coded path. Its meshes are ``package://example-robot-data/...`` URIs, so the folder
that *contains* ``example-robot-data/`` is the package directory to resolve them.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

__all__ = ["bundled_dir", "bundled_hands", "erd_share", "example_robot_data_hands", "ERD_HANDS", "HandEntry",
           "HandSource", "locate_hand"]


@dataclass(frozen=True)
class HandEntry:
    """An example-robot-data hand: its URDF (below ``robots/``), the ``root=`` link that makes it a fixed-base
    hand (None: the whole robot; single-jaw grippers, whose fixed jaw the arm moves), the fingertips (None:
    detected, :mod:`pingrasp.hand.detect`) and a one-line description."""

    urdf: str
    root: str | None
    fingertips: dict | None
    description: str


@dataclass(frozen=True)
class HandSource:
    """Where a hand known by name comes from: what :meth:`pingrasp.Hand.load` passes to ``from_urdf``."""

    path: Path
    fingertips: dict | None
    package_dirs: list
    root: str | None


def _pair(robot: str, urdf: str, root: str, kind: str, what: str) -> dict:
    """Left and right entries of a robot whose hands' palms are named with ``{side}`` (a format field)."""
    out = {}
    for side in ("left", "right"):
        s = {"left": "l", "right": "r"}[side] if "{s}" in root else side
        out[f"{robot}_{side}_{kind}"] = HandEntry(urdf, root.format(side=side, s=s, Side=side.capitalize(),
                                                                    S=side[0].upper()),
                                                  None, f"{what}, {side}")
    return out


_ALLEGRO_TIPS = {"index": "link_3.0_tip", "middle": "link_7.0_tip", "ring": "link_11.0_tip", "thumb": "link_15.0_tip"}

#: example-robot-data hands pingrasp knows by name (``pingrasp hands`` lists them; ``Hand.load(name)``).
ERD_HANDS: dict[str, HandEntry] = {
    "allegro_right_hand": HandEntry("allegro_hand_description/urdf/allegro_right_hand.urdf", "palm_link",
                                    _ALLEGRO_TIPS, "Wonik Allegro hand, right (16 joints)"),
    "allegro_left_hand": HandEntry("allegro_hand_description/urdf/allegro_left_hand.urdf", "palm_link",
                                   _ALLEGRO_TIPS, "Wonik Allegro hand, left (16 joints)"),
    "finger_edu": HandEntry("finger_edu_description/robots/finger_edu.urdf", None, {"finger": "finger_tip_link"},
                            "one finger of the TriFinger platform (3 joints)"),
    **_pair("alex_psyonic", "alex_description/urdf/alex_psyonic_hands.urdf", "{Side}_thumb_base", "hand",
            "PSYONIC Ability hands on the Alex humanoid"),
    **_pair("alex_sake", "alex_description/urdf/alex_sake_hands.urdf", "{Side}SakePalmLink", "gripper",
            "SAKE EZGripper on the Alex humanoid"),
    **_pair("baxter", "baxter_description/urdf/baxter.urdf", "{side}_gripper_base_link", "gripper",
            "Baxter parallel gripper (mimic)"),
    **_pair("g1", "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf", "{side}_hand_palm_link", "hand",
            "Unitree G1 three-finger hand"),
    "panda_hand": HandEntry("panda_description/urdf/panda.urdf", "panda_hand", None,
                            "Franka Emika Panda hand, parallel gripper (mimic)"),
    **_pair("pr2", "pr2_description/urdf/pr2.urdf", "{s}_gripper_palm_link", "gripper", "PR2 gripper (mimic)"),
    **_pair("romeo", "romeo_description/urdf/romeo.urdf", "{s}_wrist", "hand",
            "Aldebaran Romeo hand, one motor (mimic)"),
    "so100_gripper": HandEntry("so_arm_description/urdf/so100.urdf", None, None,
                               "SO-100 arm with its single-jaw gripper"),
    "so101_gripper": HandEntry("so_arm_description/urdf/so101.urdf", None, None,
                               "SO-101 arm with its single-jaw gripper"),
    **_pair("talos", "talos_data/robots/talos_full_v2.urdf", "gripper_{side}_base_link", "gripper",
            "PAL TALOS three-finger gripper, one motor (mimic)"),
    "tiago_hand": HandEntry("tiago_description/robots/tiago.urdf", "hand_palm_link", None,
                            "PAL Hey5 hand on TIAGo (three motors, transmissions)"),
    **_pair("tiago_dual", "tiago_description/robots/tiago_dual.urdf", "hand_{side}_palm_link", "hand",
            "PAL Hey5 hands on TIAGo dual"),
    **_pair("tiago_pro", "tiago_pro_description/robots/tiago_pro.urdf", "gripper_{side}_base_link", "gripper",
            "PAL TIAGo Pro parallel gripper (mimic)"),
    "z1_gripper": HandEntry("z1_description/urdf/z1.urdf", None, None, "Unitree Z1 arm with its single-jaw gripper"),
    "b1_z1_gripper": HandEntry("b1_description/urdf/b1-z1.urdf", None, None,
                               "Unitree Z1 arm and single-jaw gripper on the B1 quadruped"),
}


def bundled_dir() -> Path:
    """Folder of the bundled URDFs: the installed package ``pingrasp.urdf``, or ``urdf/`` of a checkout."""
    try:
        path = Path(str(resources.files("pingrasp.urdf")))
        if path.is_dir() and any(path.glob("*.urdf")):
            return path
    except (ModuleNotFoundError, TypeError):
        pass
    return Path(__file__).resolve().parent.parent.parent / "urdf"


def bundled_hands() -> list[str]:
    """Names of the hands shipped with pingrasp (``urdf/*.urdf``).

    Examples
    --------
    >>> bundled_hands()
    ['five_bar', 'jpl']
    """
    return sorted(p.stem for p in bundled_dir().glob("*.urdf"))


def erd_share() -> Path | None:
    """The ``share`` folder that contains ``example-robot-data/`` (its meshes' package root), or None."""
    try:
        dist = distribution("example-robot-data")
    except PackageNotFoundError:
        return None
    share = Path(dist.locate_file("cmeel.prefix/share"))
    if (share / "example-robot-data").is_dir():
        return share
    for f in dist.files or []:  # other layouts (conda, robotpkg): find it through the RECORD
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and "robots" in parts:
            i = parts.index("example-robot-data")
            return Path(dist.locate_file(Path(*parts[:i])))
    return None


def example_robot_data_hands() -> list[str]:
    """Names of the example-robot-data hands that are installed and known to pingrasp (:data:`ERD_HANDS`)."""
    share = erd_share()
    if share is None:
        return []
    return [n for n, e in ERD_HANDS.items() if (share / "example-robot-data/robots" / e.urdf).is_file()]


def locate_hand(name: str) -> HandSource | None:
    """Where the hand called ``name`` comes from (bundled or :data:`ERD_HANDS`), or None if it is unknown.

    Raises :class:`~pingrasp.errors.URDFError` when the hand is known but its package is not installed.

    Examples
    --------
    >>> locate_hand("panda_hand").root
    'panda_hand'
    """
    from ..errors import URDFError

    if not isinstance(name, str) or not name or len(name) > 200 or any(c in name for c in "/\\\0"):
        return None   # not a hand name (and never a path: names only reach the bundled folder)
    path = bundled_dir() / f"{name}.urdf"
    if name in bundled_hands() and path.is_file():
        return HandSource(path, None, [], None)
    if name in ERD_HANDS:
        share = erd_share()
        entry = ERD_HANDS[name]
        if share is None or not (share / "example-robot-data/robots" / entry.urdf).is_file():
            raise URDFError(f"hand {name!r} needs the example-robot-data package (pip install example-robot-data)")
        tips = dict(entry.fingertips) if entry.fingertips is not None else None
        return HandSource(share / "example-robot-data/robots" / entry.urdf, tips, [str(share)], entry.root)
    return None
