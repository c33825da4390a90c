"""The linearized step map of the fixed-step transient coupling (docs/interface-inertia.md).

In process (the models without FMI, as the FMUs run them): the rotor's transient step
(RotorModel.step_transient + transient_outputs, the hub loads + M a_junction of the inertia
moved to the fuselage, as the rotor FMU outputs them) is differentiated by forward
differences with respect to its state (q, qd, qdd, the generalized-alpha pseudo-
acceleration of every blade, the inflow) and the junction motion held over the step, at
the march's start state (quasi-static equilibrium, hub at rest, t = 0); the fuselage's
step (NewmarkIntegrator, linear) by unit columns. The coupled one-step maps are then

- gauss-seidel: rotor with the junction motion of t_k, fuselage with the new hub loads;
- jacobi: both with the other's outputs at t_k (the hub loads become a state);
- "GS xP": P Gauss-Seidel passes per step with rollback (transient.iterations = P);
- implicit: the rotor's step with the junction motion at t_k+1 (the converged passes),

and their spectral radii (the largest eigenvalue magnitude other than the grounded airframe's
unused trim integrals, |z| = 1 at 0/rev) say whether the march grows: > 1 grows by that
factor per step. Frozen at t = 0: the rotor turns 1/spr of a revolution per step; the frozen
map is right for the axisymmetric (yaw, vertical) modes and the blade modes, but it misses
what the turning does to the in-plane coupling. `--revolution` adds the per-step radius of
the product of one revolution's maps, each the map at 0 with the rotor's hub inputs and
outputs turned by its azimuth (`revolution_radii`: exact for identical blades in hover),
which reproduces the FMU marches' growth (docs/interface-inertia.md, the damping split).

Candidates: `--inertia` instantaneous, step (the full coupling step), step@F (F coupling
steps), rigid-body, effective@F (M_eff at F per rev); `--damping instantaneous` moves the
rotor's instantaneous hub damping C_inf (coupling.interface_damping); `--set
solver.quasi_static=axial` marches the axial DOFs without relative inertia.

    python bench/bench_transient_linear.py                         # elastic, 4 elements, 64 steps/rev, rho_inf 0.9 and 0.3
    python bench/bench_transient_linear.py --spr 32,64,128 --rho-rotor 0.3
    python bench/bench_transient_linear.py --set rotor.blade.model=rigid --set rotor.root.locked=lag,pitch --set rotor.root.flap_stiffness=0
    python bench/bench_transient_linear.py --spr 32,64 --rho-rotor 0.3,0.9 --inertia instantaneous,step,step@0.25 \
        --damping none,instantaneous --revolution --out bench/results/transient_linear_damping.json

Prints one row per case; writes bench/results/transient_linear.json. About 50 s per
(steps/rev, rotor rho_inf) for the 4-element blade (469 rotor states), on a loaded machine.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def rotor_jacobian(scenario, overrides, spr, rho_rotor):
    """(D, meta): D = d[rotor state'; hub loads'] / d[rotor state; junction disp, vel, acc]
    (hub loads as the FMU outputs them with the instantaneous inertia moved)."""
    from helicosim.scenario import load_scenario, rotor_parameters
    from helicosim_rotor.hub_inertia import effective_inertia, instantaneous_damping, model_inertia
    from helicosim_rotor.kinematics import HubMotion
    from helicosim_rotor.parameters import validate
    from helicosim_rotor.rotor import RotorModel

    s = load_scenario(scenario, list(overrides), purpose="run")
    p = {k: v for k, v in rotor_parameters(s).items() if v is not None}
    p["solver.steps_per_rev"] = spr           # the rotor's own step = the coupling step
    p["solver.newton_tolerance"] = 1e-11      # converged far below the difference step
    p["solver.rho_inf"] = rho_rotor
    m = RotorModel(validate(p))
    h = 2 * np.pi / s["rotor.omega"] / spr
    Minst = effective_inertia(m, None)
    m.start_transient(0.0)
    st0 = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in m.transient.items()}
    nb, nd = st0["q"].shape
    NR = 4 * nb * nd + 1

    def pack(st):
        return np.concatenate([st[k].ravel() for k in ("q", "qd", "qdd", "a")] + [[st["lambda0"]]])

    def unpack(x):
        st, n = dict(st0), nb * nd
        for i, k in enumerate(("q", "qd", "qdd", "a")):
            st[k] = x[i * n:(i + 1) * n].reshape(nb, nd).copy()
        st["lambda0"], st["t"] = float(x[-1]), st0["t"]
        return st

    def step(x, u):
        m.transient = unpack(x)
        hub = HubMotion(u[0:3].copy(), u[3:6].copy(), u[6:9].copy(), u[9:12].copy(), u[12:15].copy(),
                          u[15:18].copy())
        m.step_transient(0.0, h, hub)
        out = m.transient_outputs(hub)
        return pack(m.transient), out["loads"] + Minst @ u[12:18]

    z = np.r_[pack(st0), np.zeros(18)]
    x1, F1 = step(z[:NR], z[NR:])
    D = np.zeros((NR + 6, NR + 18))
    for j in range(NR + 18):
        zz = z.copy()
        e = 1e-6 * (1.0 + abs(z[j]))
        zz[j] += e
        a, b = step(zz[:NR], zz[NR:])
        D[:, j] = np.r_[a - x1, b - F1] / e
    names = list(getattr(m.blade, "dof_names", ()))
    return D, {"NR": NR, "h": h, "Minst": Minst, "nb": nb, "nd": nd, "airframe": s["fuselage.airframe"],
               "omega": s["rotor.omega"], "dof_names": names,
                 "Mrr": model_inertia(m), "Cinf": instantaneous_damping(m), "model": m}


def fuselage_map(airframe, M, rho, h, C=None):
    """(AF, Ju): fuselage state' = AF [state; hub loads] (state u, v, a, p, trim z);
    junction [disp; vel; acc] = Ju state. M: the junction mass, C: the junction damper."""
    from helicosim_fuselage import FuselageModel, load_airframe
    from helicosim_fuselage.transient import NewmarkIntegrator
    fm = FuselageModel(load_airframe(Path(airframe)))
    fm.set_junction_mass(M)
    if C is not None:
        fm.set_junction_damping(C)
    it = NewmarkIntegrator(fm, rho)
    n = fm.n
    NF = 4 * n + 6

    def step(x, F):
        it.u, it.v, it.a, it.p = (x[i * n:(i + 1) * n].copy() for i in range(4))
        it.z, it.started = x[4 * n:].copy(), True
        it.step(fm.B @ F, h)
        return np.concatenate([it.u, it.v, it.a, it.p, it.z])

    base = step(np.zeros(NF), np.zeros(6))
    AF = np.column_stack([step(e[:NF], e[NF:]) - base for e in np.eye(NF + 6)])
    O = fm.out_rows.toarray()[:6]
    Ju = np.zeros((18, NF))
    for i in range(3):
        Ju[6 * i:6 * i + 6, i * n:(i + 1) * n] = O
    return AF, Ju


def coupled_maps(D, NR, AF, Ju, passes=(2, 3)):
    NF = AF.shape[0]
    Drx, Dru, DFx, DFu = D[:NR, :NR], D[:NR, NR:], D[NR:, :NR], D[NR:, NR:]
    AFx, AFF = AF[:, :NF], AF[:, NF:]
    Z = np.zeros
    out = {
        "gauss-seidel": np.block([[Drx, Dru @ Ju], [AFF @ DFx, AFx + AFF @ DFu @ Ju]]),
        "jacobi": np.block([[Drx, Dru @ Ju, Z((NR, 6))], [Z((NF, NR)), AFx, AFF], [DFx, DFu @ Ju, Z((6, 6))]]),
    }
    for P in passes:
        U = np.hstack([Z((18, NR)), Ju])
        for _ in range(P):
            XR = np.hstack([Drx, Z((NR, NF))]) + Dru @ U
            XF = np.hstack([Z((NF, NR)), AFx]) + AFF @ (np.hstack([DFx, Z((6, NF))]) + DFu @ U)
            U = Ju @ XF
        out[f"GS x{P}"] = np.vstack([XR, XF])
    Xf = np.linalg.solve(np.eye(NF) - AFF @ DFu @ Ju, np.hstack([AFF @ DFx, AFx]))
    out["implicit"] = np.vstack([np.hstack([Drx, Z((NR, NF))]) + Dru @ Ju @ Xf, Xf])
    out["rotor alone"] = Drx
    return out


def rotated(D, NR, angle):
    """The rotor's step map at azimuth `angle` from the one at 0: the hub-motion inputs and the
    hub-load outputs turned about z (the rotor's hub response is that of the rotor at 0 seen
    in a frame turned by `angle`: exact for identical blades in axisymmetric flight, hover,
    whatever the number of blades; the blade states are in their own rotating frames)."""
    c, s_ = np.cos(angle), np.sin(angle)
    r3 = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
    Ru, Rf = np.kron(np.eye(6), r3), np.kron(np.eye(2), r3)
    out = D.copy()
    out[:NR, NR:] = D[:NR, NR:] @ Ru.T
    out[NR:, :NR] = Rf @ D[NR:, :NR]
    out[NR:, NR:] = Rf @ D[NR:, NR:] @ Ru.T
    return out


def revolution_radii(D, NR, AF, Ju, spr, passes=(2, 3)):
    """{map: (|z| per step, 0)} of the product of the spr step maps of one revolution (the
    monodromy of the time-periodic coupled system: the rotor turns 2 pi / spr a step while the
    fuselage stays), |z|^(1/spr) of its largest eigenvalue other than the neutral ones. The
    frozen map at azimuth 0 (`radius`) misses what the turning does to the in-plane coupling
    (a fixed-frame in-plane mode at w is seen at w +- Omega by the blades)."""
    prod = None
    for k in range(spr):
        maps = coupled_maps(rotated(D, NR, 2 * np.pi * k / spr), NR, AF, Ju, passes)
        prod = maps if prod is None else {n: maps[n] @ prod[n] for n in maps}
    out = {}
    for n, P in prod.items():
        w = np.linalg.eigvals(P)
        w = w[np.abs(w - 1.0) > 1e-6]
        out[n] = (float(np.max(np.abs(w)) ** (1.0 / spr)), float("nan"))
    return out


def radius(J, spr):
    """(|z|, frequency per rev) of the largest eigenvalue other than the neutral z = 1."""
    w = np.linalg.eigvals(J)
    w = w[np.abs(w - 1.0) > 1e-7]
    k = int(np.argmax(np.abs(w)))
    return float(abs(w[k])), float(abs(np.angle(w[k])) / (2 * np.pi) * spr)


def with_inertia(D, NR, Minst, M, C=None):
    """D with the hub loads + M a_junction instead of + Minst a_junction (and + C v_junction:
    the damping moved to the fuselage)."""
    out = D.copy()
    out[NR:, NR + 12:NR + 18] += M - Minst
    if C is not None:
        out[NR:, NR + 6:NR + 12] += C
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(REPO / "scenarios" / "hover-shaft-only.toml"))
    ap.add_argument("--set", action="append", default=[], help="scenario override (key=value)")
    ap.add_argument("--elements", type=int, default=4)
    ap.add_argument("--spr", default="64", help="coupling steps per revolution (comma list)")
    ap.add_argument("--rho-rotor", default="0.9,0.3", help="the rotor's solver.rho_inf (comma list)")
    ap.add_argument("--rho-fuselage", default="0.3", help="the fuselage's transient.rho_inf (comma list)")
    ap.add_argument("--inertia", default="instantaneous,step",
                    help="the inertia on the fuselage (comma list): instantaneous, step, rigid-body (M_rr), "
                           "effective@F (M_eff at F per rev), step@F (the step inertia over F coupling steps)")
    ap.add_argument("--revolution", action="store_true",
                    help="also the per-step radius of the product of one revolution's step maps (the rotor "
                         "turned 2 pi / spr a step: what decides the in-plane modes; revolution_radii)")
    ap.add_argument("--damping", default="none",
                    help="the damping on the fuselage (comma list): none, instantaneous (C_inf: "
                           "coupling.interface_damping)")
    ap.add_argument("--out", default=str(REPO / "bench" / "results" / "transient_linear.json"))
    a = ap.parse_args(argv)
    overrides = list(a.set)
    if not any(s.startswith("rotor.blade.model=") for s in overrides):
        overrides.append(f"rotor.blade.elements={a.elements}")
    rows = []
    print(f"{'spr':>4} {'rho rotor':>9} {'rho fus':>7} {'inertia':>13} {'damping':>13}  "
          + "  ".join(f"{k:>18}" for k in ("gauss-seidel", "jacobi", "GS x2", "GS x3", "implicit", "rotor alone")))
    for spr in (int(x) for x in a.spr.split(",")):
        for rr in (float(x) for x in a.rho_rotor.split(",")):
            t0 = time.perf_counter()
            D, meta = rotor_jacobian(a.scenario, overrides, spr, rr)
            NR, Minst = meta["NR"], meta["Minst"]
            Mstep = Minst - D[NR:, NR + 12:NR + 18]       # zeroes the one-step acceleration feedthrough
            Mstep = 0.5 * (Mstep + Mstep.T)
            for rf in (float(x) for x in a.rho_fuselage.split(",")):
                choices = {"instantaneous": Minst, "step": Mstep, "rigid-body": meta["Mrr"]}
                for name in a.inertia.split(","):
                    if name.startswith("effective@"):    # M_eff at a frequency (per rev)
                        from helicosim_rotor.hub_inertia import effective_inertia
                        M = effective_inertia(meta["model"], float(name[10:]) * meta["omega"])
                    elif name.startswith("step@"):       # the step inertia over a fraction of the step
                        from helicosim_rotor.hub_inertia import step_inertia
                        M = step_inertia(meta["model"], meta["h"] * float(name[5:]))
                    else:
                        M = choices[name]
                    for dname in a.damping.split(","):
                        C = meta["Cinf"] if dname == "instantaneous" else None
                        AF, Ju = fuselage_map(meta["airframe"], M, rf, meta["h"], C)
                        maps = coupled_maps(with_inertia(D, NR, Minst, M, C), NR, AF, Ju)
                        res = {k: radius(J, spr) for k, J in maps.items()}
                        rev = (revolution_radii(with_inertia(D, NR, Minst, M, C), NR, AF, Ju, spr, passes=())
                               if a.revolution else None)
                        rows.append({"steps_per_rev": spr, "rho_rotor": rr, "rho_fuselage": rf, "inertia": name,
                                     "damping": dname, "overrides": overrides, "radius": res,
                                     "revolution_radius": ({k: v[0] for k, v in rev.items()} if rev else None),
                                     "one_step_acc_feedthrough_diag": np.diag(with_inertia(D, NR, Minst, M)[NR:, NR + 12:]).tolist(),
                                     "M_diag": np.diag(M).tolist(),
                                     "C_diag": (np.diag(C).tolist() if C is not None else None),
                                     "seconds": time.perf_counter() - t0})
                        print(f"{spr:>4} {rr:>9} {rf:>7} {name:>13} {dname:>13}  "
                              + "  ".join(f"{res[k][0]:7.4f} @{res[k][1]:5.2f}/rev" for k in
                                          ("gauss-seidel", "jacobi", "GS x2", "GS x3", "implicit", "rotor alone"))
                            + (("   revolution: " + "  ".join(f"{k} {rev[k][0]:.5f}" for k in
                                                              ("gauss-seidel", "jacobi", "implicit"))) if rev else ""),
                              flush=True)
    Path(a.out).write_text(json.dumps(rows, indent=1) + "\n")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
