"""Run an exported helicosim system (`cosim export SCENARIO -o DIR` -> DIR/helicosim.ssp) with
fmpy: a small explicit fixed-step master over fmpy's FMU2Slave (docs/fmi-tools.md).

fmpy's own SSP runner (fmpy.ssp.simulate_ssp) runs the file but ignores the SSD's parameter
bindings (and rejects String parameters in a separate parameter set), so the fuselage would
not carry the rotor's inertia and the coupling diverges. This script reads the same
SystemStructure.ssd: the components, their inline parameter values ("initial" parameter
set), the connections, the start and stop time and the step (libcosim's
osp:FixedStepAlgorithm baseStepSize), and marches:

- jacobi: every FMU steps from t to t + h with the others' outputs at t (libcosim's and
  ecos's fixed-step algorithm);
- gauss-seidel: the components in the SSD's order (rotor first), each with the newest
  outputs of those before it.

Usage:
    python examples/fmpy_cosim.py DIR/helicosim.ssp [--order jacobi|gauss-seidel]
        [--stop T] [--step H] [--csv OUT.csv] [--record rotor.hub.Fz ...]

It prints the last rotor revolution's mean and 3/rev amplitude of the physical hub force Fz
(hub.Fz - (M_rr junction.acc + C_inf junction.vel)_z, M_rr (forward flight, "fuselage-current": M(t), the
rotor.inertia.* of each step) and, for elastic blades, C_inf from
resources/helicosim-export.json) and, with
--csv, writes every recorded variable (default: every connected output) at every step.
Needs only fmpy and numpy (and the FMUs' Python: numpy, scipy).
"""
from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
      "osp": "https://opensimulationplatform.com/SSP/OSPAnnotations"}


def read_ssd(text: bytes) -> dict:
    """Components (name, source, parameters), connections, start, stop and step of an SSD."""
    root = ElementTree.fromstring(text)
    comps = []
    for c in root.find("ssd:System/ssd:Elements", NS).findall("ssd:Component", NS):
        params = []
        for p in c.findall(".//ssv:ParameterSet/ssv:Parameters/ssv:Parameter", NS):
            (value,) = list(p)
            params.append((p.get("name"), value.tag.split("}")[1], value.get("value")))
        comps.append({"name": c.get("name"), "source": c.get("source"), "parameters": params})
    conns = [(c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
             for c in root.findall("ssd:System/ssd:Connections/ssd:Connection", NS)]
    ex = root.find("ssd:DefaultExperiment", NS)
    algo = None if ex is None else ex.find(".//osp:FixedStepAlgorithm", NS)
    return {"components": comps, "connections": conns,
            "start": float(ex.get("startTime", 0.0)) if ex is not None else 0.0,
            "stop": float(ex.get("stopTime")) if ex is not None and ex.get("stopTime") else None,
            "step": float(algo.get("baseStepSize")) if algo is not None else None}


class Component:
    """One FMU instance: value references by name, typed parameter setting, get/set of Reals."""

    def __init__(self, name: str, fmu: Path, workdir: Path):
        self.name = name
        md = read_model_description(str(fmu), validate=False)
        self.vars = {v.name: v for v in md.modelVariables}
        self.unzipdir = extract(str(fmu), unzipdir=str(workdir / name))
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self.unzipdir,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate(loggingOn=False)

    def vr(self, names):
        return [self.vars[n].valueReference for n in names]

    def set_parameter(self, name: str, typ: str, text: str):
        vr = self.vr([name])
        if typ == "Real":
            self.slave.setReal(vr, [float(text)])
        elif typ == "Integer":
            self.slave.setInteger(vr, [int(text)])
        elif typ == "Boolean":
            self.slave.setBoolean(vr, [text.strip().lower() in ("true", "1")])
        else:
            self.slave.setString(vr, [text])


def run(ssp, order: str = "jacobi", stop: float | None = None, step: float | None = None,
        record: list[str] | None = None) -> dict:
    """March the system of an exported .ssp; returns {"time": (n+1,), "<component>.<variable>":
    (n+1,) ...} of the recorded variables (default: every connected output), n steps."""
    if order not in ("jacobi", "gauss-seidel"):
        raise ValueError("order must be 'jacobi' or 'gauss-seidel'")
    work = Path(tempfile.mkdtemp(prefix="fmpy_cosim_"))
    comps = {}
    try:
        with zipfile.ZipFile(ssp) as z:
            z.extractall(work / "ssp")
        ssd = read_ssd((work / "ssp" / "SystemStructure.ssd").read_bytes())
        t0 = ssd["start"]
        stop = stop if stop is not None else ssd["stop"]
        h = step if step is not None else ssd["step"]
        if stop is None or h is None:
            raise ValueError("the SSD has no stop time or step: give --stop and --step")
        n = int(round((stop - t0) / h))
        order_names = [c["name"] for c in ssd["components"]]
        for c in ssd["components"]:
            comp = comps[c["name"]] = Component(c["name"], work / "ssp" / c["source"], work)
            comp.slave.setupExperiment(startTime=t0)
            for name, typ, text in c["parameters"]:
                comp.set_parameter(name, typ, text)
            comp.slave.enterInitializationMode()
        # connections grouped by the receiving component: (source comp, source vrs, target vrs)
        into = {name: [] for name in order_names}
        for a, ac, b, bc in ssd["connections"]:
            into[b].append((a, comps[a].vr([ac])[0], comps[b].vr([bc])[0]))
        record = record or [f"{a}.{ac}" for a, ac, _, _ in ssd["connections"]]
        rec = [(r.split(".", 1)[0], comps[r.split(".", 1)[0]].vr([r.split(".", 1)[1]])[0]) for r in record]
        for name in order_names:
            comps[name].slave.exitInitializationMode()
        out = np.zeros((n + 1, len(rec)))

        def outputs_now():
            return {(a, vr): comps[a].slave.getReal([vr])[0] for name in order_names for a, vr, _ in into[name]}

        def feed(name, values):
            links = into[name]
            if links:
                comps[name].slave.setReal([t for _, _, t in links], [values[(a, s)] for a, s, _ in links])

        vals = outputs_now()
        out[0] = [comps[c].slave.getReal([vr])[0] for c, vr in rec]
        for k in range(n):
            t = t0 + k * h
            if order == "jacobi":
                for name in order_names:
                    feed(name, vals)
                for name in order_names:
                    comps[name].slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                vals = outputs_now()
            else:
                for name in order_names:
                    feed(name, vals)
                    comps[name].slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                    vals = outputs_now()
            out[k + 1] = [comps[c].slave.getReal([vr])[0] for c, vr in rec]
        result = {"time": t0 + h * np.arange(n + 1)}
        result.update({r: out[:, i] for i, r in enumerate(record)})
        return result
    finally:
        for comp in comps.values():
            try:
                comp.slave.terminate()
                comp.slave.freeInstance()
            except Exception:
                pass
        shutil.rmtree(work, ignore_errors=True)


AXES = ("x", "y", "z", "rx", "ry", "rz")
INERTIA_PAIRS = tuple((a, b) for i, a in enumerate(AXES) for b in AXES[i:])


def last_revolution_fz(result: dict, info: dict) -> tuple[float, float]:
    """Mean and 3/rev amplitude of the physical hub Fz over the last rotor revolution."""
    M = np.array(info["M_rr"])
    hub = np.stack([result[f"rotor.hub.{L}"] for L in ("Fx", "Fy", "Fz", "Mx", "My", "Mz")], axis=1)
    acc = np.stack([result[f"fuselage.junction.acc.{c}"] for c in ("x", "y", "z", "rx", "ry", "rz")], axis=1)
    phys = hub - acc @ M.T
    names = [f"rotor.rotor.inertia.{x}_{y}" for x, y in INERTIA_PAIRS]
    if info.get("interface_inertia") == "fuselage-current" and all(n in result for n in names):
        # forward flight: the rotor's inertia of each step (its rotor.inertia.* outputs)
        for k in range(len(hub)):
            Mk = np.zeros((6, 6))
            for (x, y), n in zip(INERTIA_PAIRS, names):
                i, j = AXES.index(x), AXES.index(y)
                Mk[i, j] = Mk[j, i] = result[n][k]
            phys[k] = hub[k] - Mk @ acc[k]
    if info.get("C_inf") is not None:      # elastic blades: the rotor's hub damping on the fuselage too
        vel = np.stack([result[f"fuselage.junction.vel.{c}"] for c in ("x", "y", "z", "rx", "ry", "rz")], axis=1)
        phys = phys - vel @ np.array(info["C_inf"]).T
    fz = phys[:, 2]
    spr = info["steps_per_rev"]
    last = fz[-spr:]
    c = np.fft.rfft(last) / spr
    return float(last.mean()), float(2 * abs(c[3]))


def main(argv=None):
    ap = argparse.ArgumentParser(description="run an exported helicosim.ssp with fmpy")
    ap.add_argument("ssp")
    ap.add_argument("--order", default="jacobi", choices=["jacobi", "gauss-seidel"])
    ap.add_argument("--stop", type=float)
    ap.add_argument("--step", type=float)
    ap.add_argument("--csv")
    ap.add_argument("--record", nargs="*")
    args = ap.parse_args(argv)
    res = run(args.ssp, args.order, args.stop, args.step, args.record)
    with zipfile.ZipFile(args.ssp) as z:
        info = json.loads(z.read("resources/helicosim-export.json"))
    if args.csv:
        names = list(res)
        np.savetxt(args.csv, np.column_stack([res[k] for k in names]), delimiter=",",
                   header=",".join(names), comments="")
    if args.record is None and len(res["time"]) > info["steps_per_rev"]:
        mean, a3 = last_revolution_fz(res, info)
        print(f"last revolution: mean Fz {mean:.6g} N, 3/rev amplitude {a3:.6g} N "
              f"({len(res['time']) - 1} steps of {res['time'][1] - res['time'][0]:.6g} s, {args.order})")


if __name__ == "__main__":
    main()
