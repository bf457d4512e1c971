"""Figures of a run, in the paper's kinds (matplotlib, Agg; no numerics here).

Waveforms (Figs. 16, 19, 22, 26), orbits (Figs. 6, 8, 10 ...), phase
diagrams (Figs. 11, 14, 25 ...) and the normalised power spectrum
(Figs. 7, 9, 12 ...), titled, with units on the axes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .spectrum import fft_friendly, hann

MAX_POINTS = 8000  # per line: enough for the eye, cheap to draw


def _envelope(t: np.ndarray, x: np.ndarray):
    """Min/max of ``x`` per bin of samples: a thinned waveform without aliasing."""
    k = max(1, len(x) // (MAX_POINTS // 2))
    n = (len(x) // k) * k
    if k == 1 or n == 0:
        return t, x, x
    xb = x[:n].reshape(-1, k)
    return t[:n:k], xb.min(axis=1), xb.max(axis=1)


def _last(n: int) -> slice:
    """The last MAX_POINTS samples, contiguous (thinning a periodic orbit would alias it)."""
    return slice(max(0, n - MAX_POINTS), None)


def _first(n: int) -> slice:
    return slice(0, min(n, MAX_POINTS))


def run_figures(s, cfg, out: Path, key: str, steady: slice) -> list[str]:
    """Draw the waveform, orbit, phase and spectrum figures of run ``key`` into ``out``.

    ``steady`` selects the samples of the orbits' and the spectrum's steady part.
    Returns the file names written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    title = f"Simulation {cfg.case}: {cfg.bearing.value}"
    um = 1e6
    files = []
    t = s.t

    fig, axes = plt.subplots(4, 1, figsize=(10, 9), sharex=True)
    for ax, name in zip(axes, ("xc", "yc", "xj", "yj")):
        tb, lo, hi = _envelope(t, s.column(name))
        ax.fill_between(tb, lo * um, hi * um, lw=0.3)
        ax.set_ylabel(f"{name} (µm)")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{title} — waveforms")
    files.append(_save(fig, out / f"{key}_waveforms.png"))

    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    for ax, (xn, yn, what) in zip(
        axes, (("xc", "yc", "disc centre"), ("xj", "yj", "journal centre"))
    ):
        first, last = _first(len(s)), _last(len(s))
        ax.plot(
            s.column(xn)[first] * um,
            s.column(yn)[first] * um,
            lw=0.4,
            color="0.6",
            label=f"start ({t[first][-1] - t[0]:.3g} s)",
        )
        ax.plot(
            s.column(xn)[last] * um,
            s.column(yn)[last] * um,
            lw=0.6,
            label=f"end ({t[-1] - t[last][0]:.3g} s)",
        )
        if what.startswith("journal"):
            a = np.linspace(0, 2 * np.pi, 400)
            c = cfg.params.clearance * um
            ax.plot(c * np.cos(a), c * np.sin(a), "k--", lw=0.8, label="clearance")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (µm)")
        ax.set_ylabel("y (µm)")
        ax.set_title(what)
        ax.legend(fontsize=7)
    fig.suptitle(f"{title} — orbits")
    files.append(_save(fig, out / f"{key}_orbits.png"))

    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    dt = float(np.median(np.diff(t[:100])))
    pairs = (
        ("xc", s.column("vxc")),
        ("yc", s.column("vyc")),
        ("xj", np.gradient(s.column("xj"), dt)),
        ("yj", np.gradient(s.column("yj"), dt)),
    )
    last = _last(len(s))
    for ax, (name, v) in zip(axes.flat, pairs):
        ax.plot(s.column(name)[last] * um, v[last] * 1e3, lw=0.4)
        ax.set_xlabel(f"{name} (µm)")
        ax.set_ylabel(f"d{name}/dt (mm/s)")
    fig.suptitle(f"{title} — phase diagrams (last {t[-1] - t[last][0]:.3g} s)")
    files.append(_save(fig, out / f"{key}_phase.png"))

    fig, axes = plt.subplots(2, 1, figsize=(10, 7))
    fs = 1.0 / dt
    fmax = min(fs / 2, max(3 * cfg.params.speed, 1.3 * cfg.params.natural_frequency, 10.0))
    for ax, names, what in (
        (axes[0], ("xc", "yc"), "disc centre"),
        (axes[1], ("xj", "yj"), "journal centre"),
    ):
        for name in names:
            x = s.column(name)[steady]
            x = fft_friendly(x)
            w = hann(len(x))
            p = np.abs(np.fft.rfft((x - x.mean()) * w)) ** 2
            f = np.fft.rfftfreq(len(x), dt)
            sel = f <= fmax
            ax.plot(f[sel], p[sel] / p.max() if p.max() > 0 else p[sel], lw=0.7, label=name)
        ax.set_xlabel("frequency (Hz)")
        ax.set_ylabel("normalised power")
        ax.set_title(what)
        ax.legend()
    fig.suptitle(f"{title} — normalised power spectrum (steady part)")
    files.append(_save(fig, out / f"{key}_spectrum.png"))
    return files


def _save(fig, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path.name
