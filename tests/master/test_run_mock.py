"""`cosim run` end to end on mock FMUs with linear maps (closed-form fixed point).

rotor hub = theta0*A + b*junction, fuselage junction = g*hub (tests/master/mockfmu.py):
the fixed point is junction = g theta0 A/(1 - g b), hub = theta0 A/(1 - g b).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import mockfmu
from master_testutil import B_SLOW, G, subprocess_env
from helicosim.cli import main
from helicosim.mcap_log import SCHEMAS, read_messages

H_MAX = mockfmu.H_MAX


def scenario_text(fuselage_fmu, theta0=0.1, extra=""):
    # the mock maps couple every harmonic (unlike a rotor of identical blades), so the
    # blade-passage filter is off and the closed-form fixed point holds for all of them
    return (f'configuration = "coupled"\n[flight]\ntheta0 = {theta0}\n'
            f'[fuselage]\nfmu = "{fuselage_fmu}"\n[coupling]\ntolerance = 1e-12\nfilter = "none"\n{extra}')


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def used_slots(n):
    """mock slot indices (mean, cos_1..16, sin_1..16) -> summary (mean, cos[:n], sin[:n])"""
    return 0, list(range(1, n + 1)), list(range(H_MAX + 1, H_MAX + 1 + n))


def expected(series_factor, theta0, b, n):
    A = np.array(mockfmu.coefficients_A())
    m, cs, sn = used_slots(n)
    return {name: (series_factor * theta0 * A[i, m] / (1 - G * b),
                   series_factor * theta0 * A[i, cs] / (1 - G * b),
                   series_factor * theta0 * A[i, sn] / (1 - G * b)) for i, name in enumerate(
        ("Fx", "Fy", "Fz", "Mx", "My", "Mz") if series_factor == 1.0 else
        ("x", "y", "z", "rx", "ry", "rz"))}


def assert_series(got, exp, rtol):
    m, cs, sn = exp
    np.testing.assert_allclose(got["mean"], m, rtol=rtol)
    np.testing.assert_allclose(got["cos"], cs, rtol=rtol)
    np.testing.assert_allclose(got["sin"], sn, rtol=rtol)


def test_converges_to_the_closed_form_fixed_point(mocks, write_scenario, tmp_path, capsys):
    sc = write_scenario(scenario_text(mocks["fuselage"]))
    summ, log = tmp_path / "s.json", tmp_path / "run.mcap"
    code, out, err = run(["run", sc, "--rotor-fmu", mocks["rotor"], "--summary", summ,
                          "--mcap", log], capsys)
    assert code == 0, out + err
    s = json.loads(summ.read_text())
    assert s["converged"] is True and s["configuration"] == "coupled"
    n = 7  # default harmonics for 3 blades
    # tolerance: the run stops at a relative step <= 1e-12; the mock map contracts by
    # g*b = 0.9 under plain iteration, so the error is <= 1e-12 * 0.9/0.1 ~ 1e-11: 1e-9 is safe
    for name, exp in expected(1.0, 0.1, B_SLOW, n).items():
        assert_series(s["hub_loads"][name], exp, rtol=1e-9)
    for name, exp in expected(G, 0.1, B_SLOW, n).items():
        assert_series(s["junction"][name], exp, rtol=1e-9)
    assert s["thrust"] == pytest.approx(s["hub_loads"]["Fz"]["mean"], rel=1e-12)
    assert len(s["blade"]["flap"]["cos"]) == n
    assert s["iterations"] == len(s["residual_history"]) and s["residual"] <= 1e-12
    assert set(s) == {"converged", "iterations", "residual", "residual_history", "configuration",
                      "mu", "inflow_ratio", "thrust", "blade", "hub_loads", "junction"}
    assert "converged" in out


def test_set_overrides_reach_the_rotor_fmu(mocks, write_scenario, tmp_path, capsys):
    sc = write_scenario(scenario_text(mocks["fuselage"]))
    summ = tmp_path / "s.json"
    code, _, _ = run(["run", sc, "--rotor-fmu", mocks["rotor"], "--summary", summ, "--mcap",
                      tmp_path / "r.mcap", "--set", "flight.theta0=0.2", "--set", "rotor.blades=4"],
                     capsys)
    assert code == 0
    s = json.loads(summ.read_text())
    # the loads are linear in theta0 and rotor.blades=4 raises the default harmonics to 9
    assert_series(s["hub_loads"]["Fz"], expected(1.0, 0.2, B_SLOW, 9)["Fz"], rtol=1e-9)
    assert len(s["blade"]["flap"]["cos"]) == 9


def _iterations(mocks, write_scenario, tmp_path, capsys, acceleration):
    sc = write_scenario(scenario_text(mocks["fuselage"], extra="max_iterations = 400\n"))
    summ = tmp_path / f"{acceleration}.json"
    code, _, _ = run(["run", sc, "--rotor-fmu", mocks["rotor"], "--summary", summ, "--mcap",
                      tmp_path / f"{acceleration}.mcap", "--set",
                      f"coupling.acceleration={acceleration}", "--set", "coupling.tolerance=1e-8"],
                     capsys)
    assert code == 0
    return json.loads(summ.read_text())["iterations"]


def test_aitken_needs_fewer_iterations_than_constant_relaxation(mocks, write_scenario, tmp_path,
                                                                 capsys):
    # g*b = 0.9: plain iteration contracts by 0.9, constant relaxation 0.5 by 0.95, so they
    # need ~log(1e-8)/log(0.9) = 175 and ~360 iterations; Aitken's secant factor is exact
    # for this one-eigenvalue map (3 iterations).
    n_aitken = _iterations(mocks, write_scenario, tmp_path, capsys, "aitken")
    n_constant = _iterations(mocks, write_scenario, tmp_path, capsys, "constant")
    n_none = _iterations(mocks, write_scenario, tmp_path, capsys, "none")
    assert n_aitken <= 4 < n_none < n_constant


def test_divergent_case_exits_3_with_the_residual_history(mocks, write_scenario, tmp_path, capsys):
    sc = write_scenario(scenario_text(mocks["fuselage"], extra='max_iterations = 6\n'
                                      'acceleration = "none"\n'))
    summ, log = tmp_path / "s.json", tmp_path / "d.mcap"
    code, out, err = run(["run", sc, "--rotor-fmu", mocks["rotor_divergent"], "--summary", summ,
                          "--mcap", log], capsys)
    assert code == 3
    s = json.loads(summ.read_text())
    assert s["converged"] is False and s["iterations"] == 6 and len(s["residual_history"]) == 6
    # g*b = 1.5: x_k grows like 1.5^k, so the relative step tends to 1 - 1/1.5 = 1/3 and
    # never falls toward the tolerance; it is printed, summarised and logged
    assert min(s["residual_history"]) > 0.3
    assert "residual history" in out and f"{s['residual_history'][-1]:.3e}" in out
    assert "not converged after 6 iterations" in err
    status = [m for t, _, m in read_messages(log) if t == "/run/status"]
    assert status[-1]["status"] == "not-converged"
    assert "residual history" in status[-1]["message"]
    assert len([1 for t, _, _ in read_messages(log) if t == "/coupling/iteration"]) == 6


@pytest.mark.parametrize("acceleration", ["aitken", "iqn-ils", "receptance-qn"])
def test_accelerations_converge_where_plain_iteration_diverges(acceleration, mocks, write_scenario,
                                                               tmp_path, capsys):
    from master_testutil import B_DIVERGENT
    sc = write_scenario(scenario_text(mocks["fuselage"], extra=f'acceleration = "{acceleration}"\n'))
    summ = tmp_path / "s.json"
    code, out, err = run(["run", sc, "--rotor-fmu", mocks["rotor_divergent"], "--summary", summ,
                          "--mcap", tmp_path / "a.mcap"], capsys)
    assert code == 0, out + err
    s = json.loads(summ.read_text())
    # the fixed point exists (1 - g b = -0.5); the schemes are exact secant/quasi-Newton
    # steps for this one-eigenvalue affine map, so they stop within a few iterations at
    # round-off; the relative step 1e-12 and |g b| = 1.5 bound the error by ~1e-11: 1e-9
    assert s["iterations"] <= 4
    for name, exp in expected(G, 0.1, B_DIVERGENT, 7).items():
        assert_series(s["junction"][name], exp, rtol=1e-9)


def test_rotor_newton_failure_is_not_converged(mocks, write_scenario, tmp_path, capsys):
    sc = write_scenario(scenario_text(mocks["fuselage"]))
    code, _, err = run(["run", sc, "--rotor-fmu", mocks["rotor_newton_fail"], "--mcap",
                        tmp_path / "n.mcap"], capsys)
    assert code == 3 and "periodic Newton" in err


def test_failing_fmu_exits_1_and_surfaces_its_message(mocks, write_scenario, tmp_path, capsys):
    sc = write_scenario(scenario_text(mocks["fuselage"]))
    log = tmp_path / "f.mcap"
    code, out, err = run(["run", sc, "--rotor-fmu", mocks["rotor_fail"], "--mcap", log], capsys)
    assert code == 1
    assert "blade 2 stalled beyond recovery (deliberate failure)" in err
    assert "Traceback" not in err
    status = [m for t, _, m in read_messages(log) if t == "/run/status"]
    assert [m["status"] for m in status] == ["running", "failed"]
    assert "blade 2 stalled" in status[-1]["message"]


def test_failing_fmu_exits_1_in_a_real_process(mocks, write_scenario, tmp_path):
    # also guards the process exit: FMI calls after fmi2Fatal crashed the interpreter later
    sc = write_scenario(scenario_text(mocks["fuselage"]))
    p = subprocess.run([sys.executable, "-m", "helicosim.cli", "run", str(sc), "--rotor-fmu",
                        str(mocks["rotor_fail"]), "--mcap", str(tmp_path / "f.mcap")],
                       capture_output=True, text=True, env=subprocess_env(), timeout=60)
    assert p.returncode == 1, p.stderr
    assert "blade 2 stalled beyond recovery" in p.stderr and "Traceback" not in p.stderr


def test_rigid_hub_runs_the_rotor_once(mocks, write_scenario, tmp_path, capsys):
    sc = write_scenario('configuration = "rigid-hub"\n[flight]\ntheta0 = 0.1\n')
    summ, log = tmp_path / "s.json", tmp_path / "r.mcap"
    code, _, _ = run(["run", sc, "--rotor-fmu", mocks["rotor"], "--summary", summ, "--mcap", log],
                     capsys)
    assert code == 0
    s = json.loads(summ.read_text())
    assert s["iterations"] == 1 and s["residual_history"] == [] and "junction" not in s
    A = np.array(mockfmu.coefficients_A())
    assert s["hub_loads"]["Fz"]["mean"] == pytest.approx(0.1 * A[2, 0], rel=1e-12)  # zero motion
    topics = {t for t, _, _ in read_messages(log)}
    assert "/fuselage/junction" not in topics and "/rotor/hub_loads" in topics


def test_mcap_topics_schemas_and_metadata(mocks, write_scenario, tmp_path, capsys):
    from mcap.reader import make_reader

    sc = write_scenario(scenario_text(mocks["fuselage"], extra="[solver]\nsteps_per_rev = 32\n"))
    log = tmp_path / "m.mcap"
    assert run(["run", sc, "--rotor-fmu", mocks["rotor"], "--mcap", log], capsys)[0] == 0
    with open(log, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        channels = {c.topic: c for c in summary.channels.values()}
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert set(channels) == set(SCHEMAS)
    for topic, ch in channels.items():
        assert ch.message_encoding == "json"
        sch = summary.schemas[ch.schema_id]
        assert sch.encoding == "jsonschema" and json.loads(sch.data)["type"] == "object"
    assert len(schemas) == len(SCHEMAS)
    m = meta["helicosim"]
    assert m["scenario_text"] == sc.read_text()
    assert len(m["fmu.rotor.sha256"]) == 64 and len(m["fmu.fuselage.sha256"]) == 64
    assert "fmpy" in json.loads(m["versions"])

    msgs = read_messages(log)
    by = {}
    for t, lt, d in msgs:
        by.setdefault(t, []).append((lt, d))
    assert len(by["/rotor/hub_loads"]) == 32 and len(by["/fuselage/junction"]) == 32
    assert len(by["/rotor/blade"]) == 32 * 3
    assert [d["status"] for _, d in by["/run/status"]] == ["running", "converged"]
    assert msgs[-1][0] == "/run/status"  # the final status is the last record
    # log_time = simulation time: sample j at t = psi_j / Omega
    omega = 40.42
    lt, d = by["/rotor/hub_loads"][5]
    assert lt == round(d["psi"] / omega * 1e9)
    # the samples reproduce the summary series (independent evaluation here)
    s_json = tmp_path / "s2.json"
    run(["run", sc, "--rotor-fmu", mocks["rotor"], "--mcap", tmp_path / "m2.mcap",
         "--summary", s_json], capsys)
    fz = json.loads(s_json.read_text())["hub_loads"]["Fz"]
    psi = d["psi"]
    k = np.arange(1, 8)
    val = fz["mean"] + np.dot(fz["cos"], np.cos(k * psi)) + np.dot(fz["sin"], np.sin(k * psi))
    assert d["Fz"] == pytest.approx(val, rel=1e-12)
    # junction velocity: analytic d/dt of the series (psi = Omega t)
    lt, j = by["/fuselage/junction"][3]
    zs = json.loads(s_json.read_text())["junction"]["z"]
    vz = omega * (np.dot(zs["sin"], k * np.cos(k * j["psi"])) - np.dot(zs["cos"], k * np.sin(k * j["psi"])))
    assert j["vel"]["z"] == pytest.approx(vz, rel=1e-12)


def test_sigint_leaves_a_readable_mcap_marked_interrupted(mocks, write_scenario, tmp_path):
    # slow mock rotor (50 ms per doStep) and plain iteration at rate 0.9 with a tiny
    # tolerance: the run would take ~30 s, we interrupt it after two iterations
    sc = write_scenario(scenario_text(mocks["fuselage"], extra='acceleration = "none"\n'
                                      "max_iterations = 600\n"))
    log = tmp_path / "i.mcap"
    p = subprocess.Popen([sys.executable, "-m", "helicosim.cli", "run", str(sc), "--rotor-fmu",
                          str(mocks["rotor_slow"]), "--mcap", str(log),
                          "--set", "coupling.tolerance=1e-15"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=subprocess_env())
    try:
        deadline = time.monotonic() + 60
        for line in p.stdout:
            if "iteration   2" in line or time.monotonic() > deadline:
                break
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130, err
    assert "Traceback" not in err
    msgs = read_messages(log)
    status = [d for t, _, d in msgs if t == "/run/status"]
    assert status[0]["status"] == "running" and status[-1]["status"] == "interrupted"
    assert any(t == "/coupling/iteration" for t, _, _ in msgs)


def test_check_and_modes_report_missing_modules_or_files(tmp_path, capsys):
    code, _, err = run(["check", tmp_path / "none.fmu"], capsys)
    assert code == 2 and "file not found" in err
    code, _, _ = run(["run"], capsys)  # argparse usage error
    assert code == 2
