"""One FMU job in a third-party FMI host, ending through the normal interpreter shutdown
(no os._exit): `python host_job.py HOST ROTOR.fmu FUSELAGE.fmu`, prints "ok HOST".

HOST: fmpy-rotor, fmpy-fuselage (fmpy.simulate_fmu of one FMU), fmpy-both (both FMUs in
one process, one after the other), libcosim, ecos (rotor + fuselage connected, transient),
cosim (`cosim run scenarios/hover-rigid.toml` with the FMUs of ROTOR.fmu's folder, through
helicosim.cli.entry: the normal interpreter shutdown).
Used by tests/hosts/test_exit.py and bench/bench_hosts.py, which count the exit codes of
many fresh processes. The connected transient runs are short (3 fixed steps): rotor +
fuselage in transient mode diverges in third-party masters after 4-13 steps
(fmi-stack.md); the point here is the exit code, not the response.
"""
import sys

HUB = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
JUNCTION = [f"junction.{q}.{c}" for q in ("disp", "vel", "acc") for c in ("x", "y", "z", "rx", "ry", "rz")]
ROTOR_START = {"mode": "transient", "flight.theta0": 0.1}
STEP = 0.002
STEPS = 3


def fmpy_one(path, start):
    from fmpy import simulate_fmu
    res = simulate_fmu(path, stop_time=STEPS * STEP, output_interval=STEP, start_values=start)
    assert len(res) >= STEPS


def fmpy_fuselage(path):
    fmpy_one(path, {"mode": "transient"})


def libcosim(rotor, fuselage):
    from fmpy import read_model_description
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave
    ex = CosimExecution.from_step_size(step_size=int(STEP * 1e9))
    r = ex.add_local_slave(CosimLocalSlave(fmu_path=str(rotor), instance_name="rotor"))
    f = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fuselage), instance_name="fuselage"))
    vr = {}
    for idx, path in ((r, rotor), (f, fuselage)):
        vr[idx] = {v.name: v.valueReference for v in read_model_description(str(path)).modelVariables}
    ex.string_initial_value(r, vr[r]["mode"], "transient")
    ex.real_initial_value(r, vr[r]["flight.theta0"], 0.1)
    ex.string_initial_value(f, vr[f]["mode"], "transient")
    for c in HUB:
        assert ex.connect_real_variables(r, vr[r][f"hub.{c}"], f, vr[f][f"hub.{c}"]) in (0, True)
    for name in JUNCTION:
        assert ex.connect_real_variables(f, vr[f][name], r, vr[r][name]) in (0, True)
    assert ex.step(STEPS)


def ecos(rotor, fuselage):
    from ecospy.EcosSimulation import EcosSimulation
    from ecospy.EcosSimulationStructure import EcosSimulationStructure
    ss = EcosSimulationStructure()
    ss.add_model("rotor", str(rotor))
    ss.add_model("fuselage", str(fuselage))
    for c in HUB:
        ss.make_real_connection(f"rotor::hub.{c}", f"fuselage::hub.{c}")
    for name in JUNCTION:
        ss.make_real_connection(f"fuselage::{name}", f"rotor::{name}")
    ss.add_parameter_set("initial", {"rotor::mode": "transient", "rotor::flight.theta0": 0.1,
                                     "fuselage::mode": "transient"})
    sim = EcosSimulation(structure=ss, step_size=STEP)
    sim.init(parameter_set="initial")
    sim.step(STEPS)
    assert sim.get_real("rotor::hub.Fz") != 0.0
    sim.terminate()
    sim.free()


def main(host, rotor, fuselage):
    if host == "fmpy-rotor":
        fmpy_one(rotor, ROTOR_START)
    elif host == "fmpy-fuselage":
        fmpy_fuselage(fuselage)
    elif host == "fmpy-both":
        fmpy_one(rotor, ROTOR_START)
        fmpy_fuselage(fuselage)
    elif host == "libcosim":
        libcosim(rotor, fuselage)
    elif host == "ecos":
        ecos(rotor, fuselage)
    elif host == "cosim":
        import os
        import tempfile
        from pathlib import Path
        from helicosim.cli import entry
        scenario = Path(__file__).resolve().parents[2] / "scenarios" / "hover-rigid.toml"
        out = tempfile.mkdtemp(prefix="host_job_")
        import atexit
        import shutil
        atexit.register(shutil.rmtree, out, True)
        sys.argv = ["cosim", "run", str(scenario), "--fmu-dir", os.path.dirname(os.path.abspath(rotor)),
                    "--mcap", os.path.join(out, "run.mcap")]
        print("ok", host, flush=True)
        entry()
    else:
        raise SystemExit(f"unknown host {host}")
    print("ok", host, flush=True)


HOSTS = ("fmpy-rotor", "fmpy-fuselage", "fmpy-both", "libcosim", "ecos", "cosim")

if __name__ == "__main__":
    main(*sys.argv[1:4])
