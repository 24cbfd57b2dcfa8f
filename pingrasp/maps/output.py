"""Writing stiffness maps: a PNG of the workspace (matplotlib, headless) and the values as NPZ or CSV."""

from __future__ import annotations

import csv

import numpy as np

from ..errors import InvalidGraspError, PingraspError
from ..io.arguments import check_output_path
from .stiffness_map import StiffnessMap

__all__ = ["write_map"]


def write_map(result: StiffnessMap, path_png=None, path_npz=None, measure: str = "log_condition") -> None:
    """Write a stiffness map: a PNG of the workspace coloured by ``measure`` (matplotlib, headless) and the
    values as NPZ (or CSV when the path ends with ``.csv``).

    The PNG has two panels: the joint space (first two joints; a pcolormesh when ``thetas`` was a grid)
    and the fingertip workspace (x, y of the assembled points). Unassembled points are grey crosses.

    Examples
    --------
    >>> import tempfile, pathlib, pingrasp as pg
    >>> m = pg.stiffness_map(pg.Hand.load("five_bar"), "left", np.radians([[57.0, 0.0], [90.0, 45.0]]), [1.43, 1.51])
    >>> with tempfile.TemporaryDirectory() as d:
    ...     write_map(m, None, pathlib.Path(d) / "m.csv")
    ...     len((pathlib.Path(d) / "m.csv").read_text().splitlines())
    3
    """
    if not isinstance(result, StiffnessMap):
        raise InvalidGraspError(f"result must be a StiffnessMap (from pingrasp.stiffness_map), got "
                                f"{type(result).__name__}")
    values = result.measure(measure)
    if path_npz is not None:
        path_npz = check_output_path(path_npz, "path_npz")
    if path_png is not None:
        path_png = check_output_path(path_png, "path_png")
        try:
            from matplotlib.figure import Figure
        except ImportError:
            raise PingraspError("writing a PNG needs matplotlib (pip install matplotlib)") from None
        formats = Figure().canvas.get_supported_filetypes()
        if path_png.suffix.lower().lstrip(".") not in formats:
            raise InvalidGraspError(f"path_png must name an image file ({', '.join(sorted(formats))}), got "
                                    f"{str(path_png)!r:.200}")
        fig = Figure(figsize=(11, 4.5), constrained_layout=True)
        ax1, ax2 = fig.subplots(1, 2)
        th = np.degrees(result.thetas) if result.thetas.shape[1] >= 2 else None
        ok = result.assembled & np.isfinite(values)
        vmin, vmax = (np.nanmin(values[ok]), np.nanmax(values[ok])) if ok.any() else (0.0, 1.0)
        if th is not None:
            if len(result.grid_shape) == 2 and result.thetas.shape[1] == 2:
                a = th[:, 0].reshape(result.grid_shape)
                b = th[:, 1].reshape(result.grid_shape)
                im = ax1.pcolormesh(a, b, np.where(ok, values, np.nan).reshape(result.grid_shape), shading="auto",
                                    vmin=vmin, vmax=vmax, cmap="viridis")
            else:
                im = ax1.scatter(th[ok, 0], th[ok, 1], c=values[ok], s=8, vmin=vmin, vmax=vmax, cmap="viridis")
            ax1.plot(th[~result.assembled, 0], th[~result.assembled, 1], "x", color="0.6", ms=3,
                     label="not assembled")
            ax1.set_xlabel(f"{result.joint_names[0]} (deg)")
            ax1.set_ylabel(f"{result.joint_names[1]} (deg)")
            ax1.set_title("joint space")
            fig.colorbar(im, ax=ax1, label=measure)
        sc = ax2.scatter(result.position[ok, 0], result.position[ok, 1], c=values[ok], s=8, vmin=vmin, vmax=vmax,
                         cmap="viridis")
        ax2.set_aspect("equal")
        ax2.set_xlabel("x (m)")
        ax2.set_ylabel("y (m)")
        ax2.set_title(f"fingertip workspace, K_p ({result.kind})")
        fig.colorbar(sc, ax=ax2, label=measure)
        fig.savefig(str(path_png), dpi=110)
    if path_npz is not None:
        if path_npz.suffix.lower() == ".csv":
            n = result.eigenvalues.shape[1]
            with open(path_npz, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(list(result.joint_names) + ["assembled", "x", "y", "z"]
                           + [f"eig{k}" for k in range(n)] + ["condition", measure])
                for i in range(result.thetas.shape[0]):
                    w.writerow([*map(repr, result.thetas[i].tolist()), int(result.assembled[i]),
                                *map(repr, result.position[i].tolist()), *map(repr, result.eigenvalues[i].tolist()),
                                repr(float(result.condition[i])), repr(float(values[i]))])
        else:
            np.savez_compressed(path_npz, thetas=result.thetas, joint_names=np.array(result.joint_names),
                                K_p=result.K_p, eigenvalues=result.eigenvalues, condition=result.condition,
                                assembled=result.assembled, singular=result.singular, position=result.position,
                                grid_shape=np.array(result.grid_shape), kind=result.kind, measure=measure,
                                values=values)


