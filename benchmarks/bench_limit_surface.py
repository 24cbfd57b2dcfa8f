"""Benchmark: the exact limit surface of a uniform disk against brute-force Coulomb sums, in the same run.

    .venv/bin/python benchmarks/bench_limit_surface.py [--twists 1000] [--repeat 5] [--pressure uniform]

Goal (issue 9): ``load`` of 1,000 random slip twists at least 100× faster than brute-force Coulomb sums on a
300 × 600 polar grid, within 2e-6 of them (normalised: f/(μ f_n), m_n/m_max).

Where the polar grid is centred decides what "brute force" can resolve: the slip direction is discontinuous at
the rotation centre, so a grid about the disk centre is itself off by up to ~1e-5 for rotation centres inside
the disk (its cells there are that coarse), whatever the method compared with it. The goal is therefore
measured against the 300 × 600 polar grid about each twist's rotation centre (300 Gauss–Legendre nodes along
each ray, clipped to the disk, × 600 directions), where the integrand is smooth; the disk-centred grid is
reported beside it, with how far it is from a converged reference.

* fast: ``pg.limit_surface("exact", ...).load`` (ring integrals in closed form, Gauss–Legendre in ρ), warm,
  best of ``--repeat``; the surface's construction (its inversion table) is timed separately.
* brute force: Σ μ p_i û_i over the 300 (Gauss–Legendre in ρ) × 600 (uniform in φ) polar grid about the disk
  centre, vectorised over the grid and over blocks of twists.
* reference: the same integral in polar coordinates about each twist's rotation centre, where the slip
  direction is smooth (converged to ~1e-14); it shows how much of the fast–brute difference is the grid's.

Also reported (information, no goal): ``gauge`` and ``twist`` of 1,000 loads on the same surface.

    .venv/bin/python benchmarks/bench_limit_surface.py --table            # the error table of the doc
    .venv/bin/python benchmarks/bench_limit_surface.py --figure docs/limit-surfaces.png
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import pingrasp as pg  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from limit_surface_oracle import centre_polar_load, graded_gauss_legendre  # noqa: E402  (the tests' reference)

PRESSURE = {"uniform": lambda r: (r <= 1) / np.pi,
            "hertz": lambda r: 1.5 / np.pi * np.sqrt(np.clip(1 - r * r, 0, None)),
            "parabolic": lambda r: 2 / np.pi * np.clip(1 - r * r, 0, None)}


def brute_force(p, twists, nr=300, nphi=600, block=8):
    """Normalised Coulomb sums (∫p dA = 1 on the unit disk, μ = 1) on the polar grid about the centre."""
    x, w = np.polynomial.legendre.leggauss(nr)
    rho, wr = (x + 1) / 2, w / 2
    phi = (np.arange(nphi) + 0.5) * 2 * np.pi / nphi
    R, PH = np.meshgrid(rho, phi, indexing="ij")
    X, Y = (R * np.cos(PH)).ravel(), (R * np.sin(PH)).ravel()
    W = (p(R) * R * wr[:, None] * (2 * np.pi / nphi)).ravel()
    out = np.empty_like(twists)
    for i in range(0, len(twists), block):
        vx, vy, om = (twists[i:i + block, k:k + 1] for k in range(3))
        ux, uy = vx - om * Y, vy + om * X
        k = W / np.hypot(ux, uy)
        out[i:i + block] = np.stack([(ux * k).sum(1), (uy * k).sum(1), ((X * uy - Y * ux) * k).sum(1)], -1)
    return out


def brute_force_about_centre(p, twists, nr=300, nphi=600, block=4):
    """Normalised Coulomb sums on the nr × nphi polar grid about each twist's rotation centre c (unit disk,
    ∫p dA = 1, μ = 1): Gauss–Legendre along each ray from c to the disk's edge, nphi ray directions (all around
    c when c is inside the disk, over the disk's angular span otherwise). Pure translations: Σ p û = û.
    This is the brute force the goal is measured against (module docstring)."""
    x, w = np.polynomial.legendre.leggauss(nr)
    sig, wsig = (x + 1) / 2, w / 2
    out = np.empty_like(twists)
    trans = twists[:, 2] == 0
    out[trans] = twists[trans] / np.hypot(twists[trans, 0], twists[trans, 1])[:, None] * [1, 1, 0]
    idx = np.flatnonzero(~trans)
    for i in range(0, idx.size, block):
        k = idx[i:i + block]
        vx, vy, om = twists[k, 0], twists[k, 1], twists[k, 2]
        c = np.stack([-vy, vx], -1) / om[:, None]
        cc = (c * c).sum(1)
        inside = cc < 1
        b0 = np.arctan2(-c[:, 1], -c[:, 0])
        half = np.where(inside, np.pi, np.arcsin(1 / np.sqrt(np.maximum(cc, 1))))
        # all around c: midpoints (periodic, smooth integrand); over the span of an outside c: graded
        # Gauss-Legendre (the ray length vanishes like a square root at the span's ends)
        u_mid, w_mid = (np.arange(nphi) + 0.5) / nphi, np.full(nphi, 1.0 / nphi)
        u_gl, w_gl = graded_gauss_legendre(nphi)
        u = np.where(inside[:, None], u_mid, u_gl)
        beta = b0[:, None] - half[:, None] + 2 * half[:, None] * u          # (B, nphi)
        wb = 2 * half[:, None] * np.where(inside[:, None], w_mid, w_gl)
        e = np.stack([np.cos(beta), np.sin(beta)], -1)                       # (B, nphi, 2)
        ce = (e * c[:, None, :]).sum(-1)
        disc = np.sqrt(np.maximum(ce * ce - cc[:, None] + 1, 0))
        rp, rm = -ce + disc, np.maximum(-ce - disc, 0)
        r = rm[..., None] + (rp - rm)[..., None] * sig                       # (B, nphi, nr)
        Xc = c[:, None, None, :] + r[..., None] * e[:, :, None, :]
        W = p(np.hypot(Xc[..., 0], Xc[..., 1])) * r * (rp - rm)[..., None] * wsig * wb[..., None]
        sg = np.sign(om)
        out[k] = np.stack([sg * (W * -np.sin(beta)[..., None]).sum((1, 2)),
                           sg * (W * np.cos(beta)[..., None]).sum((1, 2)),
                           sg * (W * (ce[..., None] + r)).sum((1, 2))], -1)
    return out


def best_of(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def error_table(n=721):
    """Markdown table: the thesis's models against the exact disks (pg.model_error)."""
    rows = ["| pressure | m_max/(μ f_n a) | ellipse: radial (outside) | ellipse: normal | "
            "linearized: radial (inside) | linearized: normal | decoupled: radial (outside) |",
            "|---|---|---|---|---|---|---|"]
    for name in ("uniform", "hertz", "parabolic"):
        ex = pg.limit_surface("exact", 1.0, 1.0, radius=1.0, pressure=name)
        e = {m: pg.model_error(pg.limit_surface(m, 1.0, 1.0, m_max=ex.m_max), ex, n=n)
             for m in ("ellipse", "linearized", "decoupled")}
        deg = np.degrees
        rows.append(
            f"| {name} | {ex.m_max:.4f} | +{100 * e['ellipse'].max_outside:.2f} % at "
            f"{deg(e['ellipse'].angle_outside):.1f}° | {deg(e['ellipse'].max_normal_error):.2f}° at "
            f"{deg(e['ellipse'].angle_normal):.1f}° | {100 * e['linearized'].max_inside:.2f} % at "
            f"{deg(e['linearized'].angle_inside):.1f}° | {deg(e['linearized'].max_normal_error):.2f}° | "
            f"+{100 * e['decoupled'].max_outside:.2f} % at {deg(e['decoupled'].angle_outside):.1f}° |")
    return "\n".join(rows)


def figure(path, n=361):
    """(|f′|, m′) sections of the models and the exact disks, and the radial errors along the load angle."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.8))
    psi = np.linspace(0, np.pi / 2, n)
    colours = {"uniform": "C0", "hertz": "C1", "parabolic": "C2"}
    for name, col in colours.items():
        ex = pg.limit_surface("exact", 1.0, 1.0, radius=1.0, pressure=name)
        load = ex.load(np.stack([np.cos(psi), 0 * psi, np.sin(psi) / ex.lam], -1))
        ax.plot(load[:, 0], load[:, 2] / ex.m_max, col, label=f"exact, {name}")
        for model, style in (("ellipse", "-"), ("linearized", "--")):
            e = pg.model_error(pg.limit_surface(model, 1.0, 1.0, m_max=ex.m_max), ex, n=n)
            bx.plot(np.degrees(e.angle), 100 * e.radial_error, col, ls=style,
                    label=f"{model} vs exact {name}")
    t = np.linspace(0, np.pi / 2, 200)
    ax.plot(np.cos(t), np.sin(t), "k-", lw=1, label="ellipse (eq. 4.3)")
    ax.plot([1, 0], [0, 1], "k--", lw=1, label="linearized (eq. 4.4)")
    ax.plot([1, 1, 0], [0, 1, 1], "k:", lw=1, label="decoupled (eq. 4.2)")
    ax.set(xlabel="|f′| = |f_t|/(μ f_n)", ylabel="m′ = m_n/m_max", xlim=(0, 1.05), ylim=(0, 1.05),
           title="limit-surface sections (normalised)")
    ax.set_aspect("equal")
    ax.legend(fontsize=8, loc="lower left")
    bx.axhline(0, color="k", lw=0.5)
    bx.set(xlabel="load angle atan2(m′, |f′|) (deg)", ylabel="radial error r_model/r_exact − 1 (%)",
           title="distance from the exact surface along load rays", xlim=(0, 90))
    bx.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--twists", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--pressure", default="uniform", choices=sorted(PRESSURE))
    ap.add_argument("--table", action="store_true", help="print the model-error table and exit")
    ap.add_argument("--figure", metavar="PNG", help="draw the sections and errors to PNG and exit")
    args = ap.parse_args(argv)
    if args.table:
        print(error_table())
        return
    if args.figure:
        figure(args.figure)
        print(f"wrote {args.figure}")
        return
    mu, f_n, a = 1.0, 1.0, 1.0
    rng = np.random.default_rng(2024)

    pg.limit_surface("exact", mu, f_n, radius=a, pressure=args.pressure)     # imports scipy.special
    t0 = time.perf_counter()
    ls = pg.limit_surface("exact", mu, f_n, radius=a, pressure=args.pressure)
    t_build = time.perf_counter() - t0
    z = rng.normal(size=(args.twists, 3))                 # directions uniform in normalised twist space
    twists = z * [1, 1, 1 / ls.lam]
    norm = np.array([mu * f_n, mu * f_n, ls.m_max])

    ls.load(twists[:10])                                  # warm up (scipy.special)
    t_fast, fast = best_of(lambda: ls.load(twists), args.repeat)
    t0 = time.perf_counter()
    brute = brute_force_about_centre(PRESSURE[args.pressure], twists) * (mu * f_n)
    t_brute = time.perf_counter() - t0
    t0 = time.perf_counter()
    brute_disk = brute_force(PRESSURE[args.pressure], twists) * (mu * f_n)
    t_brute_disk = time.perf_counter() - t0
    ref = centre_polar_load(PRESSURE[args.pressure], 1.0, twists) * (mu * f_n)   # unit disk

    err_fb = np.abs((fast - brute) / norm).max()
    err_fr = np.abs((fast - ref) / norm).max()
    err_br = np.abs((brute_disk - ref) / norm).max(axis=1)
    ratio = t_brute / t_fast
    print(f"exact {args.pressure} disk, {args.twists} twists")
    print(f"  fast load():        {t_fast * 1e3:9.2f} ms   (surface construction {t_build * 1e3:.1f} ms)")
    print(f"  brute force, 300x600 polar grid about the rotation centre: {t_brute * 1e3:9.1f} ms")
    print(f"  speed-up: {ratio:.0f}x   [goal >= 100x: {'met' if ratio >= 100 else 'NOT met'}]")
    print(f"  max |fast - brute| (normalised): {err_fb:.2e}   "
          f"[goal <= 2e-6: {'met' if err_fb <= 2e-6 else 'NOT met'}]")
    print(f"  max |fast - reference|:          {err_fr:.2e}   (reference: 64x512 about the rotation centre)")
    print(f"  brute force on the 300x600 grid about the disk centre: {t_brute_disk * 1e3:.1f} ms "
          f"({t_brute_disk / t_fast:.0f}x), max |fast - it| = {np.abs((fast - brute_disk) / norm).max():.2e}")
    print(f"  max |brute - reference|:         {err_br.max():.2e}   (the 300x600 grid's own error; "
          f"{np.mean(err_br > 2e-6) * 100:.1f} % of the twists above 2e-6, median {np.median(err_br):.1e})")

    loads = fast * rng.uniform(0.2, 1.5, (args.twists, 1))
    ls.gauge(loads[:10])
    t_g, g = best_of(lambda: ls.gauge(loads), args.repeat)
    t_t, tw = best_of(lambda: ls.twist(loads), args.repeat)
    unit = twists / np.linalg.norm(twists, axis=1, keepdims=True)
    print(f"  gauge() of {args.twists} loads: {t_g * 1e3:.1f} ms, twist(): {t_t * 1e3:.1f} ms; round trip "
          f"|twist(load(xi)) - xi| <= {np.abs(tw - unit).max():.1e}")


if __name__ == "__main__":
    main()
