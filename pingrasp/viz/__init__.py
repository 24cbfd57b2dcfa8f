"""A 3-D view of a hand and a grasp: the links at q (URDF meshes when found, simple shapes otherwise), the contact
frames and forces, and the stiffness ellipsoid of K_e's translational block. Written as a self-contained HTML
page (three.js, embedded by trimesh; no network access) or a PNG (matplotlib, headless).

trimesh is an optional dependency (``pip install "pingrasp[view]"``); without it the functions raise a
:class:`~pingrasp.errors.PingraspError` that says so. See :mod:`pingrasp.viz.scene` and
:mod:`pingrasp.viz.render`.
"""

from .render import ViewSummary, render_grasp, render_hand
from .scene import Shape, grasp_shapes, hand_shapes, require_trimesh, stiffness_ellipsoid

__all__ = ["ViewSummary", "render_grasp", "render_hand", "Shape", "grasp_shapes", "hand_shapes",
           "require_trimesh", "stiffness_ellipsoid"]
