"""Bad airframe input: every error is the shared InputError naming the file and the
table/entry (standards: one line, file + key + problem)."""
import pytest

from helicosim_fuselage import FuselageModel, InputError, load_airframe, parse_airframe

GOOD = """
[airframe]
junction = "hub"
[nodes]
hub = [0.0, 0.0, 0.0]
mgb = [0.0, 0.0, -0.85]
[[masses]]
node = "hub"
m = 60.0
inertia = [2.0, 2.0, 4.0]
[[masses]]
node = "mgb"
m = 120.0
inertia = [7.0, 7.0, 6.0]
[[springs]]
nodes = ["hub", "mgb"]
k = [3.7e7, 3.7e7, 8.8e8, 9.4e5, 9.4e5, 7.3e5]
[[springs]]
nodes = ["mgb", "ground"]
k = [2e7, 2e7, 5e7, 3e6, 3e6, 2e6]
[stations]
hub = "hub"
"""


def build(text, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return FuselageModel(load_airframe(p)), p


def test_good_file_builds(tmp_path):
    model, _ = build(GOOD, tmp_path)
    assert model.total_mass == pytest.approx(180.0)


@pytest.mark.parametrize("edit, key, words", [
    (lambda t: t.replace('junction = "hub"', ""), "airframe.junction", "missing"),
    (lambda t: t.replace('junction = "hub"', 'junction = "nope"'), "airframe.junction", "unknown node"),
    (lambda t: t.replace('nodes = ["hub", "mgb"]', 'nodes = ["hub", "mgbx"]'), "springs[1].nodes[2]", "unknown node"),
    (lambda t: t.replace("m = 60.0", "m = -60.0"), "masses[1].m", "> 0"),
    (lambda t: t.replace("m = 60.0", "m = 0.0"), "masses[1].m", "> 0"),
    (lambda t: t.replace("m = 60.0", "m = nan"), "masses[1].m", "finite"),
    (lambda t: t.replace("m = 60.0", 'm = "sixty"'), "masses[1].m", "number"),
    (lambda t: t.replace("m = 60.0", "m = true"), "masses[1].m", "number"),
    (lambda t: t.replace("k = [2e7, 2e7, 5e7, 3e6, 3e6, 2e6]", "k = [2e7, 2e7, 5e7]"), "springs[2].k", "6 numbers"),
    (lambda t: t + "\n[extra]\nx = 1\n", "extra", "unknown key"),
    (lambda t: t.replace('node = "hub"\nm = 60.0', 'node = "hub"\nmass = 60.0'), "masses[1].mass", "unknown key"),
    (lambda t: t.replace('hub = [0.0, 0.0, 0.0]', 'hub = [0.0, 0.0]'), "nodes.hub", "3 numbers"),
    (lambda t: t.replace('hub = "hub"', 'pilot-seat = "hub"'), "stations.pilot-seat", "station names"),
    (lambda t: t.replace('hub = "hub"', 'pilot = "nowhere"'), "stations.pilot", "unknown node"),
    (lambda t: t.replace('nodes = ["hub", "mgb"]', 'nodes = ["hub", "hub"]'), "springs[1].nodes", "same node"),
    (lambda t: t.replace('[[springs]]\nnodes = ["mgb", "ground"]\nk = [2e7, 2e7, 5e7, 3e6, 3e6, 2e6]', ""),
     "airframe", "singular"),   # free-free, and the hub-mgb spring has a free DOF
])
def test_bad_input_names_file_and_key(tmp_path, edit, key, words):
    text = edit(GOOD)
    if key == "airframe":
        # free-free with a hinge: the hub-mgb spring has no torsion -> a mechanism
        text = text.replace("7.3e5]", "0.0]")
    with pytest.raises(InputError) as exc:
        build(text, tmp_path)
    e = exc.value
    assert e.file == str(tmp_path / "bad.toml")
    assert e.key == key
    assert words in e.message
    assert "\n" not in str(e) and str(e).startswith(str(tmp_path / "bad.toml"))


def test_malformed_toml(tmp_path):
    with pytest.raises(InputError) as exc:
        build(GOOD + "\n[[springs]\n", tmp_path)
    assert "malformed TOML" in exc.value.message and exc.value.file.endswith("bad.toml")


def test_missing_file(tmp_path):
    with pytest.raises(InputError) as exc:
        load_airframe(tmp_path / "none.toml")
    assert exc.value.message == "file not found"


def test_grounded_mechanism_is_reported(tmp_path):
    # a third node hanging on a spring without rotational stiffness: its rotations have
    # mass (inertia) but no stiffness -> singular stiffness after supports
    text = GOOD + """
[nodes.tail]
""".replace("[nodes.tail]\n", "") + """
"""
    text = text.replace('mgb = [0.0, 0.0, -0.85]', 'mgb = [0.0, 0.0, -0.85]\ntail = [5.0, 0.0, 0.0]')
    text += '[[masses]]\nnode = "tail"\nm = 5.0\ninertia = [1.0, 1.0, 1.0]\n'
    text += '[[springs]]\nnodes = ["tail", "mgb"]\nk = [1e6, 1e6, 1e6, 0.0, 0.0, 0.0]\nat = [5.0, 0.0, 0.0]\n'
    with pytest.raises(InputError) as exc:
        build(text, tmp_path)
    assert exc.value.key == "supports" and "singular" in exc.value.message


def test_junction_without_stiffness_or_mass(tmp_path):
    text = GOOD.replace('junction = "hub"', 'junction = "free"').replace(
        'mgb = [0.0, 0.0, -0.85]', 'mgb = [0.0, 0.0, -0.85]\nfree = [1.0, 0.0, 0.0]')
    with pytest.raises(InputError) as exc:
        build(text, tmp_path)
    assert exc.value.key == "airframe.junction" and "neither stiffness nor mass" in exc.value.message


def test_error_is_one_line_and_picklable():
    import pickle
    e = InputError("f.toml", "springs[2].k", "must be\n a list")
    assert str(e) == "f.toml: springs[2].k: must be a list"
    e2 = pickle.loads(pickle.dumps(e))
    assert (e2.file, e2.key, e2.message) == (e.file, e.key, e.message)


def test_parse_from_string_names_string():
    with pytest.raises(InputError) as exc:
        parse_airframe("[airframe]\n", "<mem>")
    assert exc.value.file == "<mem>" and exc.value.key == "nodes"


BEAM = """
[airframe]
junction = "a"
[nodes]
a = [0.0, 0.0, 0.0]
b = [1.0, 0.0, 0.0]
c = [1.0, 0.0, 0.0]
[materials.al]
E = 7e10
G = 2.7e10
rho = 2800.0
[sections.s]
A = 1e-3
Iy = 1e-6
Iz = 1e-6
J = 2e-6
[[beams]]
nodes = ["a", "b"]
material = "al"
section = "s"
[[supports]]
node = "a"
"""


@pytest.mark.parametrize("edit, key, words", [
    (lambda t: t.replace('nodes = ["a", "b"]', 'nodes = ["b", "c"]'), "beams[1].nodes", "zero-length"),
    (lambda t: t.replace('nodes = ["a", "b"]', 'nodes = ["a", "a"]'), "beams[1].nodes", "zero-length"),
    (lambda t: t.replace('section = "s"', 'section = "s"\norientation = [2.0, 0.0, 0.0]'),
     "beams[1].orientation", "parallel"),
    (lambda t: t.replace('section = "s"', 'section = "t"'), "beams[1].section", "unknown section"),
    (lambda t: t.replace('material = "al"', 'material = "steel"'), "beams[1].material", "unknown material"),
    (lambda t: t.replace("J = 2e-6\n", ""), "sections.s.J", "required"),
    (lambda t: t.replace('section = "s"', 'section = "s"\nshear = true'), "sections.s", "Asy and Asz"),
    (lambda t: t.replace('node = "a"', 'node = "a"\ndofs = ["x", "q"]'), "supports[1].dofs[2]", "one of"),
    (lambda t: t + '[[rigid_links]]\nmaster = "b"\nslaves = ["a"]\n', "airframe.junction", "rigid-link slave"),
    (lambda t: t + '[[rigid_links]]\nmaster = "b"\nslaves = ["c"]\n[[supports]]\nnode = "c"\n', "supports[2].node",
     "rigid-link slave"),
    (lambda t: t + '[damping]\nmodel = "modal"\nalpha = 1.0\n', "damping.alpha", "not used"),
])
def test_bad_beam_input(tmp_path, edit, key, words):
    with pytest.raises(InputError) as exc:
        build(edit(BEAM), tmp_path)
    assert exc.value.key == key and words in exc.value.message, str(exc.value)


def test_good_beam_builds(tmp_path):
    model, _ = build(BEAM, tmp_path)
    assert model.n == 6
