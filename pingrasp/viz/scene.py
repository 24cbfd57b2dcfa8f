"""The shapes of a view, as triangle meshes in world coordinates: the hand's links at q, the contact frames P_i,
the contact forces and the stiffness ellipsoid.

Links are placed by the hand's own Pinocchio model (the same kinematics as the grasp, so a hand loaded with
``root=`` is drawn as it is modelled); their ``<visual>`` geometry is read from the URDF by yourdfpy (meshes
loaded by trimesh, ``package://`` URIs resolved through the hand's ``package_dirs``). A link whose visual cannot
be loaded, or every link with ``meshes=False``, is drawn as simple shapes: a ball at its origin and a bone to each
child link.

The ellipsoid is that of the **translational block** K_tt = K_e[:3, :3] (planar grasps: K_e[:2, :2]), the force
per unit translation of the object with its rotation held, in the object frame B: semi-axes along the
eigenvectors of K_tt, proportional to the eigenvalues (N/m), the largest drawn at a quarter of the hand's size.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import PingraspError

__all__ = ["Shape", "require_trimesh", "hand_shapes", "grasp_shapes", "stiffness_ellipsoid", "ELLIPSOID_BLOCK"]

#: What the drawn ellipsoid is (shown in the legends).
ELLIPSOID_BLOCK = "translational block K_e[:3, :3] (object axes B; semi-axes ∝ eigenvalues, N/m)"

_GREY, _RED, _GREEN, _BLUE = (0.62, 0.64, 0.68, 1.0), (0.85, 0.15, 0.1, 1.0), (0.1, 0.65, 0.2, 1.0), (0.1, 0.3, 0.9, 1.0)
_FORCE, _ELLIPSOID, _BONE = (0.95, 0.55, 0.05, 1.0), (0.2, 0.45, 0.95, 0.35), (0.45, 0.47, 0.52, 1.0)


@dataclass(frozen=True)
class Shape:
    """A coloured triangle mesh in world coordinates: ``kind`` is ``"mesh"`` (a URDF visual), ``"link"`` (simple
    shapes of a link), ``"frame"``, ``"force"`` or ``"ellipsoid"``."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    color: tuple
    kind: str


def require_trimesh():
    """The trimesh module, or a :class:`PingraspError` naming the optional extra that installs it."""
    try:
        import trimesh
    except ImportError:
        raise PingraspError('the 3-D view needs trimesh, an optional dependency: pip install "pingrasp[view]" '
                            "(or pip install trimesh)") from None
    return trimesh


def _shape(name, mesh, color, kind, transform=None) -> Shape:
    V = np.asarray(mesh.vertices, dtype=float)
    if transform is not None:
        V = V @ transform[:3, :3].T + transform[:3, 3]
    return Shape(name, V, np.asarray(mesh.faces, dtype=int), tuple(color), kind)


def _resolve(filename: str, urdf_dir: Path, package_dirs) -> Path | None:
    if filename.startswith("package://"):
        rest = filename[len("package://"):].lstrip("/")
        for d in package_dirs:
            if (Path(d) / rest).is_file():
                return Path(d) / rest
        pkg, _, sub = rest.partition("/")
        for parent in [urdf_dir, *urdf_dir.parents]:
            if parent.name == pkg and (parent / sub).is_file():
                return parent / sub
        return None
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    p = Path(filename)
    p = p if p.is_absolute() else urdf_dir / p
    return p if p.is_file() else None


def _visual_mesh(trimesh, visual, urdf_dir: Path, package_dirs):
    """A trimesh of one ``<visual>`` in its link frame, or None if it cannot be loaded."""
    g = visual.geometry
    try:
        if g.mesh is not None:
            path = _resolve(g.mesh.filename, urdf_dir, package_dirs)
            if path is None:
                return None
            mesh = trimesh.load(str(path), force="mesh")
            if g.mesh.scale is not None:
                mesh.apply_scale(np.broadcast_to(np.asarray(g.mesh.scale, dtype=float), (3,)))
        elif g.box is not None:
            mesh = trimesh.creation.box(extents=np.asarray(g.box.size, dtype=float))
        elif g.cylinder is not None:
            mesh = trimesh.creation.cylinder(radius=float(g.cylinder.radius), height=float(g.cylinder.length))
        elif g.sphere is not None:
            mesh = trimesh.creation.icosphere(subdivisions=2, radius=float(g.sphere.radius))
        else:
            return None
    except Exception:  # noqa: BLE001 - a mesh that cannot be read is drawn as simple shapes
        return None
    if not len(getattr(mesh, "faces", ())):
        return None
    origin = visual.origin if visual.origin is not None else np.eye(4)
    mesh.apply_transform(np.asarray(origin, dtype=float))
    return mesh


def _drawn_links(hand, joint_links, joint_types) -> list[str]:
    """The hand's links: those its joints move, and the rigid body its joints are mounted on (the palm and the
    links fixed to it)."""
    model = hand.model
    parent_of = {c: (j, p) for j, (p, c) in joint_links.items()}
    base = set()
    for j in model.names[1:]:
        ln = joint_links.get(j, (None,))[0]
        while ln is not None and ln not in base:
            base.add(ln)
            up = parent_of.get(ln)
            ln = up[1] if up is not None and joint_types.get(up[0]) == "fixed" else None
    out = []
    for ln in dict.fromkeys([ln for pair in joint_links.values() for ln in pair]):
        try:
            fid = hand.frame_id(ln)
        except PingraspError:
            continue
        if model.frames[fid].parentJoint > 0 or ln in base:
            out.append(ln)
    return out


def _visuals(hand):
    """{link name: [yourdfpy Visual]} from the hand's URDF, empty if yourdfpy cannot read it."""
    try:
        import yourdfpy

        robot = yourdfpy.URDF.load(str(hand.urdf_path), build_scene_graph=False, load_meshes=False).robot
    except Exception:  # noqa: BLE001 - the kinematics (Pinocchio) already accepted the file; draw simple shapes
        return {}
    return {ln.name: list(ln.visuals) for ln in robot.links}


def hand_shapes(hand, q=None, meshes: bool = True, configuration=None) -> tuple[list[Shape], dict]:
    """The hand's links at ``q`` (as :meth:`pingrasp.Hand.configuration` takes it) or at a full Pinocchio
    ``configuration`` (nq, e.g. ``grasp.q``) as shapes, and counts ``{"links", "meshes_found",
    "meshes_missing", "size"}`` (``size``: the extent of the link origins, m)."""
    from ..hand.urdf import read_urdf
    from ..kinematics import Kinematics

    trimesh = require_trimesh()
    if hand.urdf_path is None:
        raise PingraspError(f"hand {hand.name!r} has no URDF file to draw")
    desc = read_urdf(hand.urdf_path)
    joint_links = desc.joint_links
    kin = Kinematics(hand, configuration, second_order=False) if configuration is not None else \
        hand.kinematics(q, second_order=False)
    links = _drawn_links(hand, joint_links, desc.joint_types)
    poses = {ln: kin.frame_placement(hand.frame_id(ln)).homogeneous for ln in links}
    origins = np.array([X[:3, 3] for X in poses.values()]) if poses else np.zeros((1, 3))
    size = max(float(np.ptp(origins, axis=0).max()), 0.02)
    visuals = _visuals(hand) if meshes else {}
    shapes, found, missing = [], 0, 0
    for ln in links:
        drawn = False
        for k, vis in enumerate(visuals.get(ln, [])):
            mesh = _visual_mesh(trimesh, vis, hand.urdf_path.parent, hand.package_dirs)
            if mesh is None:
                missing += 1
                continue
            found += 1
            drawn = True
            color = _GREY
            mat = getattr(vis, "material", None)
            if mat is not None and getattr(mat, "color", None) is not None and mat.color.rgba is not None:
                color = tuple(float(c) for c in mat.color.rgba)
            shapes.append(_shape(f"{ln}/visual{k}", mesh, color, "mesh", poses[ln]))
        if not drawn:
            shapes += _bones(trimesh, ln, poses, joint_links, 0.012 * size)
    return shapes, {"links": len(links), "meshes_found": found, "meshes_missing": missing, "size": size}


def _bones(trimesh, link, poses, joint_links, radius) -> list[Shape]:
    p = poses[link][:3, 3]
    out = [_shape(f"{link}/joint", trimesh.creation.icosphere(subdivisions=1, radius=1.6 * radius), _BONE, "link",
                  _translation(p))]
    for j, (parent, child) in joint_links.items():
        if parent == link and child in poses:
            c = poses[child][:3, 3]
            if np.linalg.norm(c - p) > 1e-9:
                seg = trimesh.creation.cylinder(radius=radius, segment=np.array([p, c]))
                out.append(_shape(f"{link}/bone/{j}", seg, _BONE, "link"))
    return out


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _arrow(trimesh, start, vector, radius):
    """An arrow mesh from ``start`` along ``vector`` (shaft and head)."""
    length = float(np.linalg.norm(vector))
    head = min(0.3 * length, 6 * radius)
    d = vector / length
    end_shaft = start + d * (length - head)
    shaft = trimesh.creation.cylinder(radius=radius, segment=np.array([start, end_shaft]))
    cone = trimesh.creation.cone(radius=2.5 * radius, height=head)
    z = np.array([0.0, 0.0, 1.0])
    T = trimesh.geometry.align_vectors(z, d)
    T[:3, 3] = end_shaft
    cone.apply_transform(T)
    return trimesh.util.concatenate([shaft, cone])


def stiffness_ellipsoid(K_e, planar: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending, N/m) and eigenvectors (columns, B axes) of the translational block of K_e that
    the view draws (K_e[:3, :3]; planar grasps K_e[:2, :2] padded to 3-D with a zero z axis).

    Examples
    --------
    >>> lam, V = stiffness_ellipsoid(np.diag([3.0, 1.0, 2.0, 9.0, 9.0, 9.0]))
    >>> lam.tolist(), np.abs(V[:, 0]).tolist()
    ([1.0, 2.0, 3.0], [0.0, 1.0, 0.0])
    """
    K = np.asarray(K_e, dtype=float)
    if planar:
        lam, V2 = np.linalg.eigh(0.5 * (K[:2, :2] + K[:2, :2].T))
        V = np.zeros((3, 3))
        V[:2, 1:] = V2
        V[2, 0] = 1.0
        return np.concatenate([[0.0], lam]), V
    return np.linalg.eigh(0.5 * (K[:3, :3] + K[:3, :3].T))


def grasp_shapes(grasp, K_e, size: float) -> tuple[list[Shape], dict]:
    """Contact frames (l red, m green, n blue), forces (orange arrows, the force of the finger on the object,
    from the contact point) and the ellipsoid of ``K_e`` (translucent blue, at the object frame's origin) of a
    grasp on a hand, scaled to a view of ``size`` metres; and what was drawn (scales, eigenvalues)."""
    trimesh = require_trimesh()
    shapes = []
    a, r = 0.12 * size, 0.006 * size
    for st in grasp.contacts:
        X = st.X_OP.homogeneous
        p = X[:3, 3]
        for k, color in enumerate((_RED, _GREEN, _BLUE)):
            seg = trimesh.creation.cylinder(radius=0.6 * r, segment=np.array([p, p + a * X[:3, k]]))
            shapes.append(_shape(f"{st.label}/P_{'lmn'[k]}", seg, color, "frame"))
    forces = [st.X_OP.rotation @ np.asarray(st.wrench[:3]) for st in grasp.contacts]
    fmax = max((float(np.linalg.norm(f)) for f in forces), default=0.0)
    force_scale = 0.3 * size / fmax if fmax > 0 else 0.0
    for st, f in zip(grasp.contacts, forces):
        if np.linalg.norm(f) * force_scale > 1e-6 * size:
            mesh = _arrow(trimesh, st.X_OP.translation, f * force_scale, r)
            shapes.append(_shape(f"{st.label}/force", mesh, _FORCE, "force"))
    info = {"force_scale": force_scale, "ellipsoid": None}
    if K_e is not None:
        lam, V = stiffness_ellipsoid(K_e, grasp.planar)
        lam_pos = np.clip(lam, 0.0, None)
        scale = 0.25 * size / lam_pos.max() if lam_pos.max() > 0 else 0.0
        semi = np.maximum(lam_pos * scale, 0.01 * size)           # a zero or negative axis is drawn flat
        R = grasp.object_pose.rotation @ V
        sphere = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        T = np.eye(4)
        T[:3, :3] = R @ np.diag(semi)
        T[:3, 3] = grasp.object_pose.translation
        shapes.append(_shape("K_e ellipsoid", sphere, _ELLIPSOID, "ellipsoid", T))
        info["ellipsoid"] = {"block": ELLIPSOID_BLOCK, "eigenvalues": lam, "axes_world": R,
                             "semi_axes": lam_pos * scale, "scale": scale, "unstable": bool(lam.min() < 0)}
    return shapes, info
