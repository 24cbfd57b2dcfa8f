"""``pingrasp slide FILE [--png OUT] [--csv OUT] [--json]``: one sliding contact from a YAML file.

File format (YAML; lengths in metres, angles in radians, forces in newtons)::

    # Ex. 5.3: a point finger dragged along an L
    stiffness: 85                 # a number (isotropic), a list of k diagonal entries, or a k×k matrix
    reference:                    # frame samples r_e, (N, k): k = 2 point finger (x, y), 3 soft (x, y, phi)
      - [0, 0.040]
      - [0, 0]
      - [0.05, 0]
    samples_per_segment: 200      # optional: resample each reference segment (and f_n) for the output
    f_n: 2.5                      # a number or one value per reference sample
    mu: 0.45                      # static coefficient
    mu_k: 0.367                   # optional kinetic coefficient (default mu)
    m_max: 7.0e-3                 # soft finger only: torsion limit (N·m) under mu and f_n
    model: ellipse                # soft finger only: ellipse | linearized | exact
    start: [0, 0.040]             # optional: the contact's position at the first sample

The command prints the events and the final state (``--json``: the whole result as one JSON object),
``--png`` writes :func:`pingrasp.sliding.plots.plot_slide`, ``--csv`` one row per sample (τ, r_e, r, load,
sliding, slip twist, α, error estimate). Bad input exits with code 2 and one line naming the field.

Examples
--------
>>> import argparse
>>> p = argparse.ArgumentParser(prog="pingrasp slide")
>>> setup(p)
>>> p.parse_args(["case.yaml", "--png", "out.png"]).png
'out.png'
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from ..errors import GraspFileError, InvalidGraspError
from ..results import to_json_safe
from .single import SlideResult, slide

__all__ = ["setup", "run", "read_slide_file", "MAX_SAMPLES"]

#: Most samples a slide file may resample its reference to (each costs a few hundred bytes and an integration step).
MAX_SAMPLES = 1_000_000

_KEYS = {"stiffness", "reference", "samples_per_segment", "f_n", "mu", "mu_k", "m_max", "model", "start"}


def setup(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="YAML slide file: stiffness, reference (the frame's path), f_n, mu [, mu_k, m_max, "
                        "model, start, samples_per_segment]; examples/slides/ex5_3.yaml in the repository, docs/sliding.md")
    parser.add_argument("--png", metavar="OUT", help="write a plot of the paths, force and events")
    parser.add_argument("--csv", metavar="OUT", help="write one row per sample")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")


def _field(data, key, source, required=True):
    if key not in data:
        if required:
            raise GraspFileError(f"{source}: missing field '{key}'")
        return None
    return data[key]


def read_slide_file(path) -> dict:
    """Parse a slide file into the keyword arguments of :func:`pingrasp.slide` (module docstring).

    The file is read within the bounds of every input file (:func:`pingrasp.io.read_text`: a regular UTF-8
    file of at most 5 MB; :func:`pingrasp.io.parse_yaml`: safe YAML with bounded nesting and aliases), and
    resampling may produce at most :data:`MAX_SAMPLES` samples."""
    from ..io import parse_yaml, read_text
    from ..io.files import input_path

    path = input_path(path, "slide file")
    source = path.name
    data = parse_yaml(read_text(path, "slide file"), source)
    if not isinstance(data, dict):
        raise GraspFileError(f"{source}: expected a mapping with stiffness, reference, f_n and mu")
    unknown = sorted(set(map(str, data)) - _KEYS)
    if unknown:
        raise GraspFileError(f"{source}: unknown field(s) {', '.join(unknown)} (known: {', '.join(sorted(_KEYS))})")

    def array(key, required=True):
        v = _field(data, key, source, required)
        if v is None:
            return None
        try:
            return np.array(v, dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise GraspFileError(f"{source}: {key}: must be numbers, got {v!r:.80}") from None

    ref = array("reference")
    if ref.ndim != 2 or ref.shape[1] not in (2, 3) or ref.shape[0] < 1:
        raise GraspFileError(f"{source}: reference: must be a list of [x, y] or [x, y, phi] samples, got shape "
                             f"{ref.shape}")
    k = ref.shape[1]
    K = array("stiffness")
    if K.ndim == 0:
        K = float(K) * np.eye(k)
    elif K.ndim == 1 and K.size == k:
        K = np.diag(K)
    elif K.shape != (k, k):
        raise GraspFileError(f"{source}: stiffness: must be a number, {k} diagonal entries or a {k}x{k} matrix for "
                             f"{k}-column reference samples, got shape {K.shape}")
    fn = array("f_n")
    if fn.ndim not in (0, 1) or (fn.ndim == 1 and fn.size != ref.shape[0]):
        raise GraspFileError(f"{source}: f_n: must be a number or one value per reference sample "
                             f"({ref.shape[0]}), got shape {fn.shape}")
    n = _field(data, "samples_per_segment", source, required=False)
    if n is not None:
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise GraspFileError(f"{source}: samples_per_segment: must be a positive integer, got {n!r:.60}")
        if n * max(ref.shape[0] - 1, 1) > MAX_SAMPLES:
            raise GraspFileError(f"{source}: samples_per_segment: {n} x {ref.shape[0] - 1} segments exceeds the limit "
                                 f"of {MAX_SAMPLES:,} samples")
        if ref.shape[0] >= 2:
            u = np.arange(n) / n
            ref = np.concatenate([ref[i] + u[:, None] * (ref[i + 1] - ref[i]) for i in range(ref.shape[0] - 1)]
                                 + [ref[-1:]])
            if fn.ndim == 1:
                f = np.asarray(fn, dtype=float)
                fn = np.concatenate([f[i] + u * (f[i + 1] - f[i]) for i in range(f.size - 1)] + [f[-1:]])
    model = _field(data, "model", source, required=False)
    out = dict(stiffness=K, reference=ref, f_n=fn if fn.ndim else float(fn), mu=_field(data, "mu", source),
               mu_k=_field(data, "mu_k", source, required=False), m_max=_field(data, "m_max", source, required=False),
               start=array("start", required=False))
    if model is not None:
        out["model"] = model
    return out


def _vec(v) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in np.asarray(v, dtype=float)) + ")"


def _summary(tr: SlideResult, source: str) -> list[str]:
    k = tr.r.shape[1]
    kind = "point finger (x, y), Coulomb circle" if k == 2 else f"soft finger (x, y, phi), {tr.model} surface, " \
                                                                f"lambda = {tr.lam:.6g} m"
    lines = [f"{source}: {kind}; mu_s = {tr.mu:g}, mu_k = {tr.mu_k:g}; {tr.r.shape[0]} samples",
             f"events ({len(tr.events)}):"]
    for e, tau, load in zip(tr.events, tr.event_tau, tr.event_load):
        lines.append(f"  {e.kind:<5} at tau = {tau:<10.6g} r_e = {_vec(e.r_e)}  r = {_vec(e.r)}  load = {_vec(load)}")
    if not tr.events:
        lines.append("  none: the contact sticks throughout")
    state = "sliding" if tr.sliding[-1] else "sticking"
    lines.append(f"final: r = {_vec(tr.r[-1])}, load = {_vec(tr.load[-1])} ({state}, alpha = {tr.alpha[-1]:.6g})")
    lines.append(f"status: {tr.status}; {tr.message}")
    return lines


def _write_csv(tr: SlideResult, path) -> None:
    k = tr.r.shape[1]
    axes = ["x", "y", "phi"][:k]
    head = (["tau"] + [f"r_e_{a}" for a in axes] + [f"r_{a}" for a in axes] + [f"load_{a}" for a in axes]
            + ["sliding"] + [f"twist_{a}" for a in axes] + ["f_n", "alpha", "error"])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        for i in range(tr.r.shape[0]):
            w.writerow([i, *tr.reference[i], *tr.r[i], *tr.load[i], int(tr.sliding[i]), *tr.twist[i], tr.f_n[i],
                        tr.alpha[i], tr.error[i]])


def run(args: argparse.Namespace) -> int:
    from ..io.arguments import check_output_path

    if args.png:   # bad output paths fail before the computation, not after it
        from matplotlib.figure import Figure
        formats = Figure().canvas.get_supported_filetypes()
        if Path(args.png).suffix.lower().lstrip(".") not in formats:
            raise InvalidGraspError(f"--png must name an image file ({', '.join(sorted(formats))}), got {args.png!r}")
        check_output_path(args.png, "--png")
    if args.csv:
        check_output_path(args.csv, "--csv")
    kwargs = read_slide_file(args.file)
    try:
        tr = slide(**kwargs)
    except InvalidGraspError as exc:
        raise GraspFileError(f"{Path(args.file).name}: {exc}") from None
    if args.png:
        from .plots import plot_slide
        plot_slide(tr, args.png, title=Path(args.file).stem)
    if args.csv:
        _write_csv(tr, args.csv)
    if args.json:
        print(json.dumps(to_json_safe(tr.as_dict()), allow_nan=False))
    else:
        print("\n".join(_summary(tr, Path(args.file).name)))
    return 0 if tr.status == "ok" else 1
