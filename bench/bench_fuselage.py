"""Benchmark of the fuselage model (issue 4): modal analysis and periodic response of a
~500-node airframe, plus the shipped airframes. Prints figures; asserts nothing.

    python bench/bench_fuselage.py [--nodes 500]

The synthetic airframe is a long truss-girder box (4 beam longerons with X-braced truss
bays, 12 DOF beams and axial rods), consistent mass, modal damping (2 %, 30 modes),
beam frame rings, free-free, with lumped masses at every frame: nodes = 4 x frames + hub/gearbox.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]

from helicosim_fuselage import FuselageModel, load_airframe, parse_airframe
from helicosim_fuselage.modal import modal_analysis  # noqa: E402
from helicosim_fuselage.periodic import PeriodicSolver  # noqa: E402
from helicosim_fuselage.transient import NewmarkIntegrator  # noqa: E402

OMEGA = 40.42


def synthetic_airframe(n_frames: int) -> str:
    pitch = 0.1
    corners = {"tl": (-0.8, -1.0), "tr": (0.8, -1.0), "bl": (-0.8, -2.5), "br": (0.8, -2.5)}
    lines = ["[airframe]", 'name = "bench"', 'junction = "hub"', "[nodes]",
             "hub = [0.0, 0.0, 0.0]", "mgb = [0.0, 0.0, -0.85]", "deck = [0.0, 0.0, -1.0]"]
    x0 = -pitch * n_frames / 2
    for i in range(n_frames):
        for c, (y, z) in corners.items():
            lines.append(f"f{i}_{c} = [{x0 + i * pitch:.4f}, {y}, {z}]")
    lines += ["[materials.al]", "E = 7.2e10", "G = 2.7e10", "rho = 2780.0",
              "[sections.lon]", "A = 2e-3", "Iy = 4e-6", "Iz = 4e-6", "J = 6e-6",
              "[sections.rod]", "A = 6e-4"]
    for c in corners:
        mem = ", ".join(f'["f{i}_{c}", "f{i + 1}_{c}"]' for i in range(n_frames - 1))
        lines += ["[[beams]]", f"members = [{mem}]", 'material = "al"', 'section = "lon"',
                  "orientation = [0.0, 0.0, 1.0]"]
    # frames: beam rings (they also stop the longerons spinning about their own axes)
    ring = []
    for i in range(n_frames):
        ring += [(f"f{i}_tl", f"f{i}_tr"), (f"f{i}_bl", f"f{i}_br"), (f"f{i}_tl", f"f{i}_bl"),
                 (f"f{i}_tr", f"f{i}_br")]
    mem = ", ".join(f'["{a}", "{b}"]' for a, b in ring)
    lines += ["[[beams]]", f"members = [{mem}]", 'material = "al"', 'section = "lon"',
              "orientation = [1.0, 0.0, 0.0]"]
    rods = [(f"f{i}_tl", f"f{i}_br") for i in range(n_frames)]
    for i in range(n_frames - 1):
        for a, b in (("tl", "tr"), ("bl", "br"), ("tl", "bl"), ("tr", "br")):
            rods += [(f"f{i}_{a}", f"f{i + 1}_{b}"), (f"f{i}_{b}", f"f{i + 1}_{a}")]
    mem = ", ".join(f'["{a}", "{b}"]' for a, b in rods)
    lines += ["[[trusses]]", f"members = [{mem}]", 'material = "al"', 'section = "rod"']
    mid = n_frames // 2
    lines += ["[[rigid_links]]", 'master = "deck"',
              f'slaves = ["f{mid}_tl", "f{mid}_tr", "f{mid + 1}_tl", "f{mid + 1}_tr"]',
              "[[springs]]", 'nodes = ["hub", "mgb"]', "k = [3.74e7, 3.74e7, 8.8e8, 9.4e5, 9.4e5, 7.26e5]",
              "at = [0.0, 0.0, -0.275]",
              "[[springs]]", 'nodes = ["mgb", "deck"]', "k = [2e7, 2e7, 5e7, 3e6, 3e6, 2e6]", "at = [0.0, 0.0, -1.0]",
              "[[masses]]", 'node = "hub"', "m = 60.0", "inertia = [2.0, 2.0, 4.0]",
              "[[masses]]", 'node = "mgb"', "m = 120.0", "inertia = [7.0, 7.0, 6.0]"]
    for i in range(n_frames):
        for c in corners:
            lines += ["[[masses]]", f'node = "f{i}_{c}"', "m = 4.0"]
    lines += ["[damping]", 'model = "modal"', "ratio = 0.02", "modes = 30",
              "[stations]", 'nose = "f0_br"', f'tail = "f{n_frames - 1}_tl"']
    return "\n".join(lines) + "\n"


def timed(label, fn, repeat=1):
    t = time.perf_counter()
    for _ in range(repeat):
        out = fn()
    dt = (time.perf_counter() - t) / repeat
    print(f"  {label:<48s} {dt * 1e3:10.2f} ms")
    return out


def bench(name, make_model, nh=16):
    print(f"{name}:")
    model = timed("parse + assemble (+ modal damping setup)", make_model)
    print(f"  {'nodes / reduced DOFs':<48s} {model.airframe.n_nodes:6d} / {model.n}")
    res = timed("modal analysis, 20 elastic modes (auto)", lambda: modal_analysis(model, n_modes=20))
    el = res.hz[~res.rigid]
    print(f"  {'first elastic modes [Hz]':<48s} " + " ".join(f"{f:.2f}" for f in el[:5]))
    if model.n > 1000:
        timed("modal analysis, 20 elastic modes (sparse)", lambda: modal_analysis(model, n_modes=20, method="sparse"))
    per = timed(f"periodic setup ({nh} harmonics + mean)", lambda: PeriodicSolver(model, OMEGA, nh))
    rng = np.random.default_rng(0)
    fm, fc, fs = rng.normal(size=6), rng.normal(size=(nh, 6)), rng.normal(size=(nh, 6))
    timed("periodic response, one doStep (after setup)", lambda: per.solve(fm, fc, fs), repeat=200)
    integ = NewmarkIntegrator(model)
    h = 2 * np.pi / OMEGA / 200
    f = model.B @ rng.normal(size=6)
    timed("transient: first step (factorization)", lambda: integ.step(f, h))
    timed("transient: one Newmark step", lambda: integ.step(f, h), repeat=200)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", type=int, default=500)
    args = ap.parse_args()
    frames = max(4, (args.nodes - 3) // 4)
    text = synthetic_airframe(frames)
    bench(f"synthetic airframe ({4 * frames + 3} nodes)", lambda: FuselageModel(parse_airframe(text)))
    for af in ("shaft-only", "as350-class", "as350-class-stiff"):
        path = ROOT / "fmus" / "fuselage" / "airframes" / f"{af}.toml"
        bench(af, lambda: FuselageModel(load_airframe(path)))


if __name__ == "__main__":
    main()
