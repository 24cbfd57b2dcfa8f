"""Where hands come from: the URDFs bundled with pingrasp and the example-robot-data package.

example-robot-data is a cmeel wheel with no Python module: its files live under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots`` and are found through the distribution's
metadata, with no hard-coded path. Its meshes are ``package://example-robot-data/...`` URIs, so the folder
that *contains* ``example-robot-data/`` is the package directory to resolve them.
"""

from __future__ import annotations

from importlib import resources
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

__all__ = ["bundled_dir", "bundled_hands", "erd_share", "example_robot_data_hands", "ERD_HANDS", "locate_hand"]

#: example-robot-data hands pingrasp knows by name: URDF sub-path and fingertip frames.
ERD_HANDS = {
    "allegro_right_hand": ("allegro_hand_description/urdf/allegro_right_hand.urdf",
                           {"index": "link_3.0_tip", "middle": "link_7.0_tip",
                            "ring": "link_11.0_tip", "thumb": "link_15.0_tip"}),
    "allegro_left_hand": ("allegro_hand_description/urdf/allegro_left_hand.urdf",
                          {"index": "link_3.0_tip", "middle": "link_7.0_tip",
                           "ring": "link_11.0_tip", "thumb": "link_15.0_tip"}),
    "finger_edu": ("finger_edu_description/robots/finger_edu.urdf", {"finger": "finger_tip_link"}),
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
    """Names of the example-robot-data hands that are installed and known to pingrasp."""
    share = erd_share()
    if share is None:
        return []
    return [n for n, (sub, _) in ERD_HANDS.items() if (share / "example-robot-data/robots" / sub).is_file()]


def locate_hand(name: str) -> tuple[Path, dict | None, list[str]] | None:
    """``(urdf_path, fingertips or None, package_dirs)`` of a hand known by name, or None if unknown.

    Raises :class:`~pingrasp.errors.URDFError` when the hand is known but its package is not installed."""
    from ..errors import URDFError

    path = bundled_dir() / f"{name}.urdf"
    if path.is_file():
        return path, None, []
    if name in ERD_HANDS:
        share = erd_share()
        sub, tips = ERD_HANDS[name]
        if share is None or not (share / "example-robot-data/robots" / sub).is_file():
            raise URDFError(f"hand {name!r} needs the example-robot-data package (pip install example-robot-data)")
        return share / "example-robot-data/robots" / sub, dict(tips), [str(share)]
    return None
