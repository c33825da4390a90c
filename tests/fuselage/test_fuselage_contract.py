"""`helicosim.contract.check_fuselage_fmu`: the junction contract of docs/fmi-interface.md.
A complying FMU gives no problems; a doctored copy with a renamed, a removed and a
mis-declared variable gives exactly those three."""
import re
import zipfile

from helicosim_fmi.contract import fuselage_required as expected_variables

from helicosim.contract import check_fuselage_fmu


def doctor(src, dst, edits):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                for pattern, repl in edits:
                    text, n = re.subn(pattern, repl, text, count=1)
                    assert n == 1, pattern
                data = text.encode()
            zout.writestr(item, data)


def test_shipped_fmu_complies(shaft_only_fmu):
    assert check_fuselage_fmu(shaft_only_fmu) == []


def test_contract_size():
    # 3 parameters, 6 loads x (33 + 1) inputs, 6 components x (33 + 3) outputs
    assert len(expected_variables()) == 3 + 6 * 34 + 6 * 36


def test_doctored_fmu_lists_every_problem(shaft_only_fmu, tmp_path):
    bad = tmp_path / "bad.fmu"
    doctor(shaft_only_fmu, bad, [
        (r'name="junction\.disp\.x"', 'name="junction.displacement.x"'),             # renamed
        (r'<ScalarVariable name="junction\.periodic\.z\.cos_3"', '<ScalarVariable name="junction.periodic.z.cosine_3"'),
        (r'(<ScalarVariable name="hub\.Fz"[^>]*causality=")input(")', r'\1local\2'),   # wrong causality
    ])
    problems = check_fuselage_fmu(bad)
    assert problems == [
        "hub.Fz: causality is 'local', expected 'input'",
        "missing variable junction.periodic.z.cos_3 (Real output)",
        "missing variable junction.disp.x (Real output)",
    ] or sorted(problems) == sorted([
        "hub.Fz: causality is 'local', expected 'input'",
        "missing variable junction.periodic.z.cos_3 (Real output)",
        "missing variable junction.disp.x (Real output)",
    ])


def test_unreadable_file(tmp_path):
    p = tmp_path / "x.fmu"
    p.write_text("not a zip")
    problems = check_fuselage_fmu(p)
    assert len(problems) == 1 and "cannot read" in problems[0]


def test_optional_junction_groups_all_or_none():
    """The optional junction mass and damping parameters (docs/interface-inertia.md): none of
    a group is fine (a third-party fuselage FMU couples without the split), a partial or
    mistyped group is listed variable by variable."""
    from types import SimpleNamespace

    from helicosim.contract import optional_group_problems
    from helicosim_fmi import contract as c
    names = c.junction_damping_names()
    par = SimpleNamespace(type="Real", causality="parameter", variability="fixed")
    assert optional_group_problems({}, names, "junction damping") == []
    assert optional_group_problems({n: par for n in names}, names, "junction damping") == []
    partial = {n: par for n in names[:5]}
    out = optional_group_problems(partial, names, "junction damping")
    assert len(out) == len(names) - 5 and all("of the junction damping (5 of 21 present)" in o for o in out)
    wrong = dict({n: par for n in names}, **{names[0]: SimpleNamespace(type="Real", causality="input",
                                                                         variability="continuous")})
    out = optional_group_problems(wrong, names, "junction damping")
    assert len(out) == 2 and all(names[0] in o for o in out)
