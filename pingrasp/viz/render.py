"""Writing a view: a self-contained HTML page (trimesh's three.js viewer, the scene embedded as a base64 glTF, no
network access) and a PNG (matplotlib's Agg backend with one depth-sorted Poly3DCollection; headless)."""

from __future__ import annotations

import html as html_escape
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InvalidGraspError
from ..io.arguments import check_flag, check_output_path, check_type
from ..results import Result
from .scene import ELLIPSOID_BLOCK, Shape, grasp_shapes, hand_shapes, require_trimesh

__all__ = ["ViewSummary", "render_grasp", "render_hand", "write_html", "write_png", "MAX_PNG_FACES"]

#: Faces drawn in a PNG at most (large meshes are thinned for matplotlib; the HTML keeps every face).
MAX_PNG_FACES = 120_000


@dataclass(frozen=True, eq=False)
class ViewSummary(Result):
    """What :func:`render_grasp` / :func:`render_hand` drew and wrote.

    Attributes
    ----------
    html, png : str or None
        The files written.
    links, meshes_found, meshes_missing, contacts : int
        Links drawn; URDF visuals loaded, and not found or unreadable (drawn as simple shapes).
    ellipsoid : dict or None
        ``block`` (what is drawn: :data:`~pingrasp.viz.scene.ELLIPSOID_BLOCK`), ``eigenvalues`` (N/m),
        ``axes_world`` (columns), ``semi_axes`` (m), ``scale`` (m per N/m), ``unstable``.
    force_scale : float
        Arrow length per newton (m/N).
    legend : tuple of str
    """

    html: str | None
    png: str | None
    links: int
    meshes_found: int
    meshes_missing: int
    contacts: int
    ellipsoid: dict | None
    force_scale: float
    legend: tuple


def _legend(title: str, stats: dict, info: dict | None, n_contacts: int) -> tuple:
    lines = [title, f"{stats['links']} links ({stats['meshes_found']} meshes"
                    + (f", {stats['meshes_missing']} not found: simple shapes" if stats["meshes_missing"] else "")
                    + ")"]
    if n_contacts:
        lines.append(f"{n_contacts} contacts: frames P_i (l red, m green, n blue into the object); forces of the "
                     f"fingers on the object (orange, {info['force_scale']:.3g} m/N)")
    if info and info.get("ellipsoid"):
        e = info["ellipsoid"]
        lam = ", ".join(f"{v:.4g}" for v in e["eigenvalues"])
        lines.append(f"ellipsoid: {ELLIPSOID_BLOCK}; eigenvalues {lam} N/m"
                     + ("; NEGATIVE: unstable" if e["unstable"] else ""))
    return tuple(lines)


def write_html(shapes: list[Shape], path, legend: tuple = ()) -> Path:
    """A self-contained HTML page of the shapes (trimesh's three.js template; the scene is embedded)."""
    trimesh = require_trimesh()
    from trimesh.viewer.notebook import scene_to_html

    scene = trimesh.Scene()
    for s in shapes:
        mesh = trimesh.Trimesh(vertices=s.vertices, faces=s.faces, process=False)
        rgba = (np.clip(np.asarray(s.color), 0, 1) * 255).astype(np.uint8)
        mesh.visual.face_colors = np.tile(rgba, (len(s.faces), 1))
        scene.add_geometry(mesh, node_name=s.name, geom_name=s.name)
    page = scene_to_html(scene)
    text = "<br>".join(html_escape.escape(line) for line in legend)
    overlay = ('<div style="position:absolute;top:8px;left:8px;font:13px sans-serif;background:rgba(255,255,255,0.8);'
               f'padding:6px;max-width:60%">{text}</div>')
    page = page.replace('<div id="container"></div>', '<div id="container"></div>' + overlay, 1)
    if legend:
        page = page.replace("<title>trimesh: threejs viewer</title>",
                            f"<title>{html_escape.escape(legend[0])}</title>", 1)
    path = Path(path)
    path.write_text(page, encoding="utf-8")
    return path


def _shaded_faces(shapes: list[Shape]):
    """(triangles (k, 3, 3), colours (k, 4)) of all shapes, Lambert-shaded, large meshes thinned."""
    total = sum(len(s.faces) for s in shapes)
    keep_every = max(1, int(np.ceil(total / MAX_PNG_FACES)))
    tris, cols = [], []
    light = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    for s in shapes:
        F = s.faces if (s.kind != "mesh" or keep_every == 1) else s.faces[::keep_every]
        if not len(F):
            continue
        T = s.vertices[F]
        n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
        shade = 0.45 + 0.55 * np.abs(n @ light)
        c = np.tile(np.asarray(s.color, dtype=float), (len(F), 1))
        c[:, :3] *= shade[:, None]
        tris.append(T)
        cols.append(c)
    return np.concatenate(tris), np.concatenate(cols)


def write_png(shapes: list[Shape], path, legend: tuple = (), size=(1000, 800)) -> Path:
    """A PNG of the shapes with matplotlib (Agg; no display needed).

    Examples
    --------
    >>> import os, tempfile
    >>> tri = Shape("t", np.array([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0.05]]), np.array([[0, 1, 2]]),
    ...             (0.2, 0.4, 0.9, 1.0), "link")
    >>> p = write_png([tri], os.path.join(tempfile.mkdtemp(), "t.png"), ("a triangle",), size=(200, 150))
    >>> p.read_bytes()[1:4]
    b'PNG'
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    fig = Figure(figsize=(size[0] / 100, size[1] / 100), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    tris, cols = _shaded_faces(shapes)
    ax.add_collection3d(Poly3DCollection(tris, facecolors=cols, edgecolors="none"))
    lo, hi = tris.reshape(-1, 3).min(axis=0), tris.reshape(-1, 3).max(axis=0)
    c, half = 0.5 * (lo + hi), 0.5 * float((hi - lo).max()) or 0.05
    ax.set_xlim(c[0] - half, c[0] + half)
    ax.set_ylim(c[1] - half, c[1] + half)
    ax.set_zlim(c[2] - half, c[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=25, azim=-60)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    if legend:
        fig.suptitle(legend[0], fontsize=12)
        fig.text(0.01, 0.01, "\n".join(legend[1:]), fontsize=8, va="bottom")
    path = Path(path)
    fig.savefig(str(path), format="png")
    return path


def _write(shapes, stats, info, n_contacts, title, html, png) -> ViewSummary:
    legend = _legend(title, stats, info, n_contacts)
    html_path = str(write_html(shapes, html, legend)) if html is not None else None
    png_path = str(write_png(shapes, png, legend)) if png is not None else None
    return ViewSummary(html_path, png_path, stats["links"], stats["meshes_found"], stats["meshes_missing"], n_contacts,
                       (info or {}).get("ellipsoid"), float((info or {}).get("force_scale", 0.0)), legend)


def _check_outputs(html, png, meshes, title) -> None:
    """Output paths, flags and titles checked before anything is drawn."""
    for name, path in (("html", html), ("png", png)):
        if path is not None:
            check_output_path(path, name)
    check_flag(meshes, "meshes")
    if title is not None and not isinstance(title, str):
        raise InvalidGraspError(f"title must be a string, got {title!r:.60}")


def render_hand(hand, q=None, html=None, png=None, meshes: bool = True, title: str | None = None) -> ViewSummary:
    """Draw a hand at ``q`` (default configuration if None) to an HTML page and/or a PNG."""
    from ..hand import Hand

    check_type(hand, "hand", Hand, "a pingrasp.Hand")
    _check_outputs(html, png, meshes, title)
    shapes, stats = hand_shapes(hand, q, meshes)
    return _write(shapes, stats, None, 0, title or f"{hand.name}", html, png)


def render_grasp(grasp, html=None, png=None, stiffness=None, meshes: bool = True,
                 title: str | None = None) -> ViewSummary:
    """Draw a grasp: the hand at the grasp's configuration, the contact frames and forces, and the ellipsoid
    of the translational block of K_e (``stiffness``: a :class:`~pingrasp.stiffness.GraspStiffness`, computed
    if None; the rest of K_e is not drawn).

    """
    from ..grasp import Grasp
    from ..stiffness import GraspStiffness, grasp_stiffness

    check_type(grasp, "grasp", Grasp, "a pingrasp.Grasp")
    if grasp.hand is None:
        raise InvalidGraspError("render_grasp needs a grasp on a hand (Grasp.from_matrices has no geometry to draw)")
    if stiffness is not None:
        check_type(stiffness, "stiffness", GraspStiffness, "a GraspStiffness (from pingrasp.grasp_stiffness) or None")
    _check_outputs(html, png, meshes, title)
    hand = grasp.hand
    shapes, stats = hand_shapes(hand, meshes=meshes, configuration=grasp.q)
    K_e = (stiffness if stiffness is not None else grasp_stiffness(grasp)).K_e
    extra, info = grasp_shapes(grasp, K_e, stats["size"])
    name = f"{hand.name}: {len(grasp.contacts)} contacts, K_e"
    return _write(shapes + extra, stats, info, len(grasp.contacts), title or name, html, png)
