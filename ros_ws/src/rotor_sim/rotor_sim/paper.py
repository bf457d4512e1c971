"""Reproduce Simulations 1-5 of the seed paper and compare with what it states.

``python -m rotor_sim paper --out DIR`` runs the ten runs of Table 1 at the
Table's durations and steps on all cores, repeats each at half the step
(convergence) and the cavitated ones under a second reading of the supply
pressure, writes the paper's kinds of figures (:mod:`rotor_sim.plots`),
``results.json`` and ``report.md``.  The numerics here know nothing of
plotting; the claims compared against live in ``config/paper_claims.yaml``.
"""

from __future__ import annotations

import json
import logging
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable

import numpy as np
import yaml

from .cases import load_table, resolve_run, table_path
from .report import clean_json
from .simulation import Samples, run, steps_per_sample
from .spectrum import hann, interpolate_peak

log = logging.getLogger(__name__)

#: Readings of the Table.  "literal" is the default case data; the others
#: are named departures investigated by the report.
READINGS: dict[str, dict[str, float]] = {
    "literal": {},
    # The supply-pressure term 2 R L p0 of Eq. (7) dwarfs the static load in
    # every case (see the report); this reading drops it.
    "no_supply_pressure": {"supply_pressure": 0.0},
    # The Nomenclature's "2W static load" could be read as W = 2 m g per
    # bearing (the whole disc's weight on each); this reading doubles g.
    "double_weight": {"gravity": 2 * 9.81},
}
OUTPUT_RATE = 2000.0  # Hz, at most (as the offline command line)
SPECTRUM_FRACTION = 0.1  # spectra and steady-state figures from the last 10 % of the record ...
SPECTRUM_MIN = 10.0  # ... but at least this many seconds (or the whole record)
SIGNALS = ("xc", "yc", "xj", "yj")


@dataclass(frozen=True)
class Job:
    """One run of the reproduction: a case and bearing under a reading, at a step factor.

    ``dt_factor`` scales the Table's step, ``duration`` (s) replaces the Table's
    when given, ``plots`` asks for the figures.
    """

    case: int
    bearing: str
    reading: str = "literal"
    dt_factor: float = 1.0
    duration: float | None = None  # None = the Table's
    plots: bool = False

    @property
    def key(self) -> str:
        """Name of the run in results.json, e.g. ``sim2_cavitated_literal_dt0.5``."""
        half = "" if self.dt_factor == 1.0 else f"_dt{self.dt_factor:g}"
        return f"sim{self.case}_{self.bearing}_{self.reading}{half}"


def claims_path() -> Path:
    """Path of ``paper_claims.yaml`` (what the paper says of each run), beside Table 1."""
    return table_path().with_name("paper_claims.yaml")


def load_claims() -> list[dict]:
    """The paper's claims, one dict per run, from :func:`claims_path`."""
    with open(claims_path(), encoding="utf-8") as fh:
        return yaml.safe_load(fh)["runs"]


def spectral_peaks(x: np.ndarray, fs: float, n: int = 5) -> list[dict]:
    """The ``n`` strongest peaks of the normalised power spectrum of ``x`` sampled at ``fs`` Hz.

    Each peak is a dict of its frequency (Hz) and relative power.
    """
    if len(x) < 16:
        return []
    # a length with small prime factors (a record of N + 1 samples can be prime: a very slow FFT)
    x = x[len(x) % 2048 :] if len(x) > 8192 else x
    w = hann(len(x))
    amp = 2.0 * np.abs(np.fft.rfft((x - x.mean()) * w)) / w.sum()
    df = fs / len(x)
    p = amp * amp
    if p.max() <= 0:
        return []
    loc = np.nonzero((p[1:-1] > p[:-2]) & (p[1:-1] >= p[2:]))[0] + 1
    loc = loc[loc >= 2]
    loc = loc[np.argsort(p[loc])[::-1]]
    chosen: list[int] = []
    for k in loc:
        if all(abs(k - c) > 3 for c in chosen):
            chosen.append(int(k))
        if len(chosen) == n:
            break
    pmax = max(p[k] for k in chosen) if chosen else 1.0
    out = []
    for k in chosen:
        pk = interpolate_peak(amp, k, df)
        out.append(
            {
                "frequency": pk.frequency,
                "relative_power": float(p[k] / pmax),
                "amplitude": pk.amplitude,
            }
        )
    return out


def steady_part(s: Samples) -> slice:
    """The part of the record spectra and steady-state numbers use: last 10 %, at least 10 s."""
    T = s.t[-1] - s.t[0]
    span = min(T, max(SPECTRUM_MIN, SPECTRUM_FRACTION * T))
    return slice(int(np.searchsorted(s.t, s.t[-1] - span)), None)


def features(s: Samples, clearance: float, whole_record: bool = False) -> dict:
    """Numbers the report compares: spectra peaks, orbit radii, journal eccentricity range."""
    fs = 1.0 / float(np.median(np.diff(s.t[:100]))) if len(s) > 2 else float("nan")
    st = steady_part(s)
    out: dict[str, Any] = {
        "sample_rate": fs,
        "steady_from": float(s.t[st][0]),
        "steady_to": float(s.t[-1]),
        "peaks": {},
    }
    if whole_record:
        out["peaks_whole_record"] = {}
    for name in SIGNALS:
        out["peaks"][name] = spectral_peaks(s.column(name)[st], fs)
        if whole_record:
            # the paper does not say which part of the record its spectra use: the whole one, for
            # comparison
            out["peaks_whole_record"][name] = spectral_peaks(s.column(name), fs)
    xc, yc = s.column("xc")[st], s.column("yc")[st]
    r = np.hypot(xc - xc.mean(), yc - yc.mean())
    out["disc_orbit"] = {
        "centre": [float(xc.mean()), float(yc.mean())],
        "radius_min": float(r.min()),
        "radius_max": float(r.max()),
        "radius_mean": float(r.mean()),
    }
    ej = np.hypot(s.column("xj"), s.column("yj")) / clearance
    out["journal_eps"] = {
        "steady_min": float(ej[st].min()),
        "steady_max": float(ej[st].max()),
        "overall_max": float(ej.max()),
    }
    return out


def run_job(job: Job, out_dir: str | None) -> dict:
    """One run (in a worker process): simulate, measure, and draw its figures."""
    logging.basicConfig(level=logging.WARNING)
    cfg = resolve_run(job.case, job.bearing, READINGS[job.reading])
    dt = cfg.dt * job.dt_factor
    duration = job.duration or cfg.duration
    stride = steps_per_sample(dt, None, OUTPUT_RATE)
    t0 = time.perf_counter()
    s = run(cfg.params, cfg.bearing, dt, duration, stride=stride)
    wall = time.perf_counter() - t0
    res: dict[str, Any] = {
        "key": job.key,
        "case": job.case,
        "bearing": job.bearing,
        "reading": job.reading,
        "dt": dt,
        "duration": duration,
        "steps": int(round(duration / dt)),
        "wall_time_s": wall,
        "natural_frequency": cfg.params.natural_frequency,
        "speed": cfg.params.speed,
        "static_load": cfg.params.static_load,
        "supply_force": cfg.params.supply_force,
        "clearance": cfg.params.clearance,
        "contact": None
        if s.error is None
        else {"time": s.error.time, "eccentricity": s.error.eccentricity},
        "simulated_to": float(s.t[-1]),
    }
    res.update(
        features(s, cfg.params.clearance, whole_record=job.plots) if len(s) > 32 else {"peaks": {}}
    )
    if job.plots and out_dir:
        from . import plots

        res["figures"] = plots.run_figures(s, cfg, Path(out_dir), job.key, steady_part(s))
    return res


def matches(freq: float, peaks: list[dict], min_power: float = 0.01) -> dict | None:
    """The strongest peak within max(1 Hz, 5 %) of ``freq`` (Hz).

    Only peaks of at least ``min_power`` (relative power) count; None if there is none.
    """
    tol = max(1.0, 0.05 * freq)
    best = None
    for p in peaks:
        if p["relative_power"] >= min_power and abs(p["frequency"] - freq) <= tol:
            if best is None or p["relative_power"] > best["relative_power"]:
                best = p
    return best


def verdict(
    claim: dict, res: dict, others: dict[str, dict], peaks: str = "peaks"
) -> tuple[str, str]:
    """(agrees|differs, reason) for one run against its claim, with the spectra of ``peaks``."""
    if res.get("contact"):
        c = res["contact"]
        return (
            "differs",
            f"the journal reached the wall at t = {c['time']:.4g} s (epsilon "
            f"{c['eccentricity']:.5f})",
        )
    reasons = []
    allpeaks = [p for name in SIGNALS for p in res[peaks].get(name, [])]
    for f in claim.get("frequencies", []):
        m = matches(f, allpeaks)
        if m is None:
            top = ", ".join(f"{p['frequency']:.2f}" for p in res["peaks"].get("xc", [])[:3])
            reasons.append(f"no line near {f:g} Hz (disc x peaks: {top} Hz)")
    want_r = claim.get("disc_orbit_radius")
    if want_r and not (0.5 * want_r <= res["disc_orbit"]["radius_max"] <= 2 * want_r):
        reasons.append(
            f"disc orbit radius {res['disc_orbit']['radius_max']:.3g} m, not ~{want_r:g} m"
        )
    if claim.get("journal_near_clearance") and res["journal_eps"]["steady_max"] < 0.9:
        reasons.append(
            f"journal orbit reaches only epsilon {res['journal_eps']['steady_max']:.3f}"
        )
    ref = claim.get("differs_from_case")
    if ref:
        other = others.get(f"sim{ref}_{res['bearing']}_{res['reading']}")
        if other and not other.get("contact"):
            a, b = res["disc_orbit"]["radius_mean"], other["disc_orbit"]["radius_mean"]
            fa = {round(p["frequency"], 1) for p in res["peaks"]["xc"][:3]}
            fb = {round(p["frequency"], 1) for p in other["peaks"]["xc"][:3]}
            if abs(a - b) <= 0.05 * max(a, b) and fa == fb:
                reasons.append(
                    f"the final motion equals Simulation {ref}'s (orbit radius {a:.3g} m, same "
                    "lines)"
                )
    return ("agrees", "") if not reasons else ("differs", "; ".join(reasons))


def convergence(res: dict, half: dict | None) -> dict:
    """How far a run moves at half its step (``half``): shifts and verdict; {} without one."""
    if half is None:
        return {}
    out: dict[str, Any] = {"dt_half": half["dt"]}
    if bool(res.get("contact")) != bool(half.get("contact")):
        out.update(
            converged=False,
            reason="journal contact "
            + ("only at the Table's step" if res.get("contact") else "only at half the step"),
        )
        return out
    if res.get("contact"):
        ta, tb = res["contact"]["time"], half["contact"]["time"]
        out.update(
            converged=abs(ta - tb) < 0.05 * ta,
            contact_times=[ta, tb],
            reason=f"journal contact at both steps, at t = {ta:.4g} s and {tb:.4g} s",
        )
        return out
    f1 = res["peaks"]["xc"][0]["frequency"] if res["peaks"]["xc"] else float("nan")
    f2 = half["peaks"]["xc"][0]["frequency"] if half["peaks"]["xc"] else float("nan")
    df = 1.0 / max(1e-9, res["steady_to"] - res["steady_from"])
    r1, r2 = res["disc_orbit"]["radius_mean"], half["disc_orbit"]["radius_mean"]
    e1, e2 = res["journal_eps"]["steady_max"], half["journal_eps"]["steady_max"]
    rel = abs(r1 - r2) / max(abs(r2), 1e-300)
    # converged: the dominant line stays within 1.5 bins or 0.1 %, the orbit within 5 %, epsilon
    # within 0.01
    out.update(
        dominant_shift_hz=abs(f1 - f2),
        radius_change_rel=rel,
        journal_eps_change=abs(e1 - e2),
        resolution_hz=df,
        converged=bool(
            abs(f1 - f2) <= max(1.5 * df, 1e-3 * abs(f1)) and rel <= 0.05 and abs(e1 - e2) <= 0.01
        ),
    )
    return out


def plan(duration: float | None, with_convergence: bool, with_readings: bool) -> list[Job]:
    """The jobs: every case and bearing, plus half-step and alternative-reading repeats.

    ``duration`` (s) replaces the Table's when given.
    """
    jobs = []
    for case in sorted(load_table()):
        for bearing in ("uncavitated", "cavitated"):
            jobs.append(Job(case, bearing, "literal", 1.0, duration, plots=True))
            if with_convergence:
                jobs.append(Job(case, bearing, "literal", 0.5, duration))
            if with_readings and bearing == "cavitated":
                jobs.append(Job(case, bearing, "no_supply_pressure", 1.0, duration))
            if with_readings:
                jobs.append(Job(case, bearing, "double_weight", 1.0, duration))
    return jobs


def reproduce(
    out: Path,
    duration: float | None = None,
    jobs: int | None = None,
    with_convergence: bool = True,
    with_readings: bool = True,
    progress: Callable[[int, int, str], None] | None = None,
) -> dict:
    """Run everything; write figures, results.json and report.md into ``out``; return results."""
    out.mkdir(parents=True, exist_ok=True)
    todo = plan(duration, with_convergence, with_readings)
    table = load_table()

    def cost(j: Job) -> float:  # RK4 steps of a job
        cfg = resolve_run(j.case, j.bearing, table=table)
        return (j.duration or cfg.duration) / (cfg.dt * j.dt_factor)

    todo.sort(key=cost, reverse=True)  # longest first: both cores stay busy to the end
    t0 = time.perf_counter()
    results: dict[str, dict] = {}
    workers = jobs or os.cpu_count() or 1
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        futs = {pool.submit(run_job, j, str(out)): j for j in todo}
        for i, fut in enumerate(as_completed(futs), 1):
            r = fut.result()
            results[r["key"]] = r
            if progress:
                progress(i, len(todo), f"{r['key']} ({r['wall_time_s']:.1f} s)")
    total = time.perf_counter() - t0
    claims = load_claims()
    rows = []
    for c in claims:
        key = f"sim{c['case']}_{c['bearing']}_literal"
        res = results[key]
        res["convergence"] = convergence(res, results.get(key + "_dt0.5"))
        res["verdict"], res["reason"] = verdict(c, res, results)
        if "peaks_whole_record" in res:
            res["verdict_whole_record"], res["reason_whole_record"] = verdict(
                c, res, results, "peaks_whole_record"
            )
        alt = results.get(f"sim{c['case']}_{c['bearing']}_no_supply_pressure")
        if alt:
            alt["verdict"], alt["reason"] = verdict(c, alt, results)
        dw = results.get(f"sim{c['case']}_{c['bearing']}_double_weight")
        if dw:
            dw["verdict"], dw["reason"] = verdict(c, dw, results)
        rows.append((c, res, alt))
    summary = {
        "wall_time_s": total,
        "workers": workers,
        "duration": duration,
        "runs": results,
        "total_steps": sum(r["steps"] for r in results.values()),
    }
    (out / "results.json").write_text(json.dumps(clean_json(summary), indent=1, allow_nan=False))
    (out / "report.md").write_text(render_report(rows, summary))
    return summary


def _peaks_text(res: dict, name: str = "xc", n: int = 3, which: str = "peaks") -> str:
    ps = res.get(which, {}).get(name, [])[:n]
    return ", ".join(f"{p['frequency']:.2f} Hz ({p['relative_power']:.2f})" for p in ps) or "–"


def render_report(rows, summary) -> str:
    """The text of report.md: the paper's claims against the runs, verdicts, readings examined."""
    dur = summary.get("duration")
    span = (
        "the Table's durations and steps"
        if dur is None
        else f"the Table's steps for {dur:g} s each (short version)"
    )
    L = [
        "# Reproduction of Simulations 1–5 (seed paper, Table 1)",
        "",
        f"Ten runs at {span} ({summary['total_steps']:.3g} RK4 steps in all, with the half-step "
        f"and alternative-reading repeats), {summary['wall_time_s']:.1f} s wall on "
        f"{summary['workers']} worker(s).  Spectra and steady-state numbers come from the last "
        "10 % of each record (at least 10 s); peaks are of the normalised power spectrum, "
        "relative power in brackets.",
        "",
        "| run | the paper says | this project computes | verdict |",
        "|---|---|---|---|",
    ]
    for c, r, _alt in rows:
        name = f"Sim. {c['case']} {c['bearing']}"
        if r.get("contact"):
            got = f"journal reaches the wall at t = {r['contact']['time']:.4g} s"
        else:
            got = (
                f"disc x: {_peaks_text(r)}; journal x: {_peaks_text(r, 'xj')}; disc orbit radius "
                f"{r['disc_orbit']['radius_mean']:.3g} m; journal ε "
                f"{r['journal_eps']['steady_min']:.3f}–{r['journal_eps']['steady_max']:.3f}"
            )
        v = r["verdict"] + (f": {r['reason']}" if r["reason"] else "")
        L.append(f"| {name} | {c['quote']} | {got} | {v} |")
    L += [
        "",
        "## Convergence (the same run at half the step)",
        "",
        "Converged means: the dominant disc line moves by at most 1.5 spectral bins or 0.1 %, the "
        "disc orbit radius by at most 5 % and the journal's largest eccentricity ratio by at most "
        "0.01.",
        "",
        "| run | dt | result |",
        "|---|---|---|",
    ]
    for c, r, _ in rows:
        cv = r.get("convergence") or {}
        if not cv:
            text = "not run"
        elif "dominant_shift_hz" in cv:
            text = (
                f"{'converged' if cv['converged'] else '**not converged**'}: dominant line moves "
                f"{cv['dominant_shift_hz']:.3g} Hz, disc orbit radius "
                f"{100 * cv['radius_change_rel']:.2g} %, journal ε {cv['journal_eps_change']:.2g}"
            )
        else:
            text = (
                "converged" if cv.get("converged") else "**not converged**"
            ) + f": {cv.get('reason', '')}"
        L.append(f"| Sim. {c['case']} {c['bearing']} | {r['dt']:g} s | {text} |")
    L += [
        "",
        "## Interpretation: the supply-pressure term 2RLp0 of Eq. (7)",
        "",
        "| case | W = m g per bearing | 2 R L p0 (p0 = 2 bar) | ratio | cavitated, literal | "
        "cavitated, p0 = 0 |",
        "|---|---|---|---|---|---|",
    ]
    for c, r, alt in rows:
        if c["bearing"] != "cavitated":
            continue
        lit = r["verdict"] + (f" ({r['reason']})" if r["reason"] else "")
        al = (
            "–"
            if alt is None
            else alt["verdict"] + (f" ({alt['reason']})" if alt["reason"] else "")
        )
        L.append(
            f"| {c['case']} | {r['static_load']:.4g} N | {r['supply_force']:.4g} N | "
            f"{r['supply_force'] / r['static_load']:.3g} | {lit} | {al} |"
        )
    ratios = {
        c["case"]: r["supply_force"] / r["static_load"]
        for c, r, _ in rows
        if c["bearing"] == "cavitated"
    }
    big = [k for k, v in ratios.items() if v > 1]
    L += [
        "",
        "With p0 = 2 bar the constant tangential term 2RLp0 of Eq. (7) acts whatever the "
        "eccentricity; it exceeds the static load W in case(s) "
        f"{', '.join(map(str, big)) or 'none'} (up to {max(ratios.values()):.3g} × W), where it "
        "drives the journal round the bearing rather than letting the film carry the load.  "
        "Compare the two last columns to see whether the literal value or p0 = 0 (the named "
        "reading `no_supply_pressure`, i.e. `--set supply_pressure=0`) reproduces what the paper "
        "reports; the Table's literal value stays the default case data.",
        "",
        "## Interpretation: the weight per bearing",
        "",
        "Table 1's m is read as the disc mass per bearing (the disc is 2m, Fig. 1) and W = m g as "
        "the load per bearing.  The reading `double_weight` (W = 2 m g per bearing) gives:",
        "",
        "| run | literal (W = m g) | double_weight (W = 2 m g) |",
        "|---|---|---|",
    ]

    def fmt(x):
        return x["verdict"] + (f" ({x['reason']})" if x["reason"] else "")

    for c, r, _ in rows:
        dw = summary["runs"].get(f"sim{c['case']}_{c['bearing']}_double_weight")
        if dw is None:
            continue
        L.append(f"| Sim. {c['case']} {c['bearing']} | {fmt(r)} | {fmt(dw)} |")
    L += [
        "",
        "## Interpretation: the part of the record the spectra come from",
        "",
        "The paper does not say.  Verdicts with the spectra of the whole record instead of its "
        "last 10 %:",
        "",
        "| run | last 10 % | whole record | whole-record disc x peaks |",
        "|---|---|---|---|",
    ]
    for c, r, _ in rows:
        if "verdict_whole_record" not in r:
            continue
        L.append(
            f"| Sim. {c['case']} {c['bearing']} | {r['verdict']} | {r['verdict_whole_record']}"
            f"{' (' + r['reason_whole_record'] + ')' if r['reason_whole_record'] else ''} | "
            f"{_peaks_text(r, 'xc', 3, 'peaks_whole_record')} |"
        )
    L += [
        "",
        "Other readings kept literal: W = m g per bearing (the Nomenclature's 2m disc and 2W "
        "load); ω = 2π × the Table's Hz (Simulations 3–5's 15.92 and 31.83 Hz are 100 and 200 "
        "rad/s); Eq. (5) as printed, without the factor π of the classical full-film short "
        "bearing.",
        "",
    ]
    return "\n".join(L)
