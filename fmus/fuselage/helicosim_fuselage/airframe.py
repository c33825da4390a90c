"""Airframe data files (TOML): parsing and validation into plain data objects.

The airframe is the structure of the paper's eq. (32),
[M_F]{u_F''} + [C_F]{u_F'} + [K_F]{u_F} = {f_HF(t)} + {f_F(t)}, written in the hub /
fuselage frame R0 (x aft, y starboard, z up the shaft; SI units). The format is
documented in README.md ("Fuselage"); in short:

    [airframe]      name, description, junction (node), mass_matrix, trim_frequency
    [nodes]         NAME = [x, y, z]
    [materials.M]   E, G, rho
    [sections.S]    A, Iy, Iz, J, Asy, Asz, nsm
    [[beams]]       nodes | members, material, section, orientation, offset_a, offset_b,
                    shear, divisions, nsm
    [[trusses]]     nodes | members, material, section, nsm
    [[masses]]      node, m, inertia, offset
    [[springs]]     nodes = [A, B | "ground"], k, c, at
    [[rigid_links]] master, slaves
    [[supports]]    node, dofs
    [damping]       model = "none" | "rayleigh" | "modal", alpha, beta, ratio, modes
    [stations]      NAME = node

Every problem raises `AirframeError(file, key, message)` with a dotted key such as
"springs[2].k" (array entries are numbered from 1, as a user counts them).
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .errors import AirframeError

GROUND = "ground"                       # reserved node name: the fixed ground
DOF_NAMES = ("x", "y", "z", "rx", "ry", "rz")
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")   # FMI-safe station names
_NODE_RE = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_\-]*$")


# --------------------------------------------------------------------------- data objects

@dataclass(frozen=True)
class Material:
    name: str
    E: float       # Young's modulus [Pa]
    G: float       # shear modulus [Pa]
    rho: float     # density [kg/m^3]


@dataclass(frozen=True)
class Section:
    name: str
    A: float                 # area [m^2]
    Iy: float | None         # second moment about local y [m^4] (bending in local x-z)
    Iz: float | None         # second moment about local z [m^4] (bending in local x-y)
    J: float | None          # torsion constant [m^4]
    Asy: float | None        # shear area for shear along local y [m^2]
    Asz: float | None        # shear area for shear along local z [m^2]
    nsm: float               # non-structural mass per length [kg/m]


@dataclass(frozen=True)
class Beam:
    key: str                 # "beams[3]" (+ member index) for messages
    a: int
    b: int
    material: Material
    section: Section
    orientation: np.ndarray  # vector in the local x-z plane (OpenSees vecxz convention)
    offset_a: np.ndarray     # rigid end offset from node a to the flexible end [m], R0
    offset_b: np.ndarray
    shear: bool              # Timoshenko shear deformation
    nsm: float               # non-structural mass per length [kg/m] (section's + entry's)


@dataclass(frozen=True)
class Truss:
    key: str
    a: int
    b: int
    material: Material
    A: float
    nsm: float


@dataclass(frozen=True)
class Mass:
    key: str
    node: int
    m: float
    inertia: np.ndarray      # 3x3 rotary inertia about the mass's own CG, R0 axes [kg m^2]
    offset: np.ndarray       # CG position relative to the node [m]


@dataclass(frozen=True)
class Spring:
    key: str
    a: int
    b: int | None            # None: to ground
    k: np.ndarray            # 6 diagonal stiffnesses (N/m, N m/rad) in R0 axes
    c: np.ndarray            # 6 diagonal damping coefficients (N s/m, N m s/rad)
    at: np.ndarray           # point where the spring acts (rigid arms to its nodes)


@dataclass(frozen=True)
class RigidLink:
    key: str
    master: int
    slaves: tuple[int, ...]


@dataclass(frozen=True)
class Support:
    key: str
    node: int
    dofs: tuple[int, ...]    # fixed DOFs, 0..5 = x y z rx ry rz


@dataclass(frozen=True)
class Damping:
    model: str = "none"      # "none" | "rayleigh" | "modal"
    alpha: float = 0.0       # Rayleigh mass factor [1/s]
    beta: float = 0.0        # Rayleigh stiffness factor [s]
    ratio: float = 0.0       # modal damping ratio of the elastic modes
    modes: int = 30          # modal: number of lowest elastic modes that get `ratio`


@dataclass
class Airframe:
    file: str
    name: str
    description: str
    node_names: list[str]
    coords: np.ndarray                  # (n_nodes, 3) [m]
    junction: int
    stations: dict[str, int]
    mass_matrix: str = "consistent"     # "consistent" | "lumped" (beams and trusses)
    trim_frequency: float = 0.1         # Hz, free-free transient trim (see model.py)
    materials: dict[str, Material] = field(default_factory=dict)
    sections: dict[str, Section] = field(default_factory=dict)
    beams: list[Beam] = field(default_factory=list)
    trusses: list[Truss] = field(default_factory=list)
    masses: list[Mass] = field(default_factory=list)
    springs: list[Spring] = field(default_factory=list)
    rigid_links: list[RigidLink] = field(default_factory=list)
    supports: list[Support] = field(default_factory=list)
    damping: Damping = field(default_factory=Damping)

    @property
    def n_nodes(self) -> int:
        return len(self.node_names)

    def node_index(self, name: str) -> int:
        return self.node_names.index(name)

    @property
    def grounded(self) -> bool:
        """True when supports or springs to ground hold the airframe (not free-free)."""
        return bool(self.supports) or any(s.b is None for s in self.springs)


# --------------------------------------------------------------------------- reader helpers

class _Reader:
    def __init__(self, file: str):
        self.file = file

    def error(self, key, message):
        return AirframeError(self.file, key, message)

    def table(self, value, key) -> dict:
        if not isinstance(value, dict):
            raise self.error(key, f"must be a table, got {_tname(value)}")
        return value

    def keys(self, tbl: dict, key: str, allowed, required=()):
        for k in tbl:
            if k not in allowed:
                raise self.error(_join(key, k), f"unknown key (allowed: {', '.join(allowed)})")
        for k in required:
            if k not in tbl:
                raise self.error(_join(key, k), "missing")

    def real(self, value, key, *, positive=False, nonneg=False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"must be a number, got {_tname(value)}")
        v = float(value)
        if not math.isfinite(v):
            raise self.error(key, f"must be finite, got {v}")
        if positive and not v > 0:
            raise self.error(key, f"must be > 0, got {v:g}")
        if nonneg and not v >= 0:
            raise self.error(key, f"must be >= 0, got {v:g}")
        return v

    def integer(self, value, key, *, minimum=None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"must be an integer, got {_tname(value)}")
        if minimum is not None and value < minimum:
            raise self.error(key, f"must be >= {minimum}, got {value}")
        return int(value)

    def string(self, value, key, choices=None) -> str:
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {_tname(value)}")
        if choices is not None and value not in choices:
            raise self.error(key, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        return value

    def boolean(self, value, key) -> bool:
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {_tname(value)}")
        return value

    def vector(self, value, key, n, **kw) -> np.ndarray:
        if not isinstance(value, list) or len(value) != n:
            raise self.error(key, f"must be a list of {n} numbers")
        return np.array([self.real(v, f"{key}[{i + 1}]", **kw) for i, v in enumerate(value)])


def _join(key, sub):
    return f"{key}.{sub}" if key else sub


def _tname(v):
    return {bool: "boolean", int: "integer", float: "number", str: "string",
            list: "list", dict: "table"}.get(type(v), type(v).__name__)


# --------------------------------------------------------------------------- parsing

TOP_LEVEL = ("airframe", "nodes", "materials", "sections", "beams", "trusses", "masses",
             "springs", "rigid_links", "supports", "damping", "stations")


def load_airframe(path) -> Airframe:
    """Read and validate an airframe TOML file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise AirframeError(path, None, "file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise AirframeError(path, None, f"cannot read: {exc}") from None
    return parse_airframe(text, str(path))


def parse_airframe(text: str, file: str = "<string>") -> Airframe:
    """Parse and validate airframe TOML text; `file` names it in error messages."""
    r = _Reader(file)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise AirframeError(file, None, f"malformed TOML: {exc}") from None
    r.keys(data, "", TOP_LEVEL, required=("airframe", "nodes"))

    head = r.table(data["airframe"], "airframe")
    r.keys(head, "airframe", ("name", "description", "junction", "mass_matrix", "trim_frequency"),
           required=("junction",))
    name = r.string(head.get("name", Path(file).stem), "airframe.name")
    description = r.string(head.get("description", ""), "airframe.description")
    mass_matrix = r.string(head.get("mass_matrix", "consistent"), "airframe.mass_matrix",
                           ("consistent", "lumped"))
    trim_frequency = r.real(head.get("trim_frequency", 0.1), "airframe.trim_frequency", positive=True)

    # nodes
    nodes_tbl = r.table(data["nodes"], "nodes")
    if not nodes_tbl:
        raise r.error("nodes", "no nodes given")
    names: list[str] = []
    coords: list[np.ndarray] = []
    for nname, xyz in nodes_tbl.items():
        key = f"nodes.{nname}"
        if nname == GROUND:
            raise r.error(key, f"'{GROUND}' is reserved for the fixed ground")
        if not _NODE_RE.match(nname):
            raise r.error(key, "node names use letters, digits, '_' and '-'")
        names.append(nname)
        coords.append(r.vector(xyz, key, 3))
    index = {n: i for i, n in enumerate(names)}

    def node_ref(value, key, allow_ground=False):
        nm = r.string(value, key)
        if allow_ground and nm == GROUND:
            return None
        if nm not in index:
            raise r.error(key, f"unknown node {nm!r}")
        return index[nm]

    junction = node_ref(head["junction"], "airframe.junction")

    # materials and sections
    materials: dict[str, Material] = {}
    for mname, m in r.table(data.get("materials", {}), "materials").items():
        key = f"materials.{mname}"
        m = r.table(m, key)
        r.keys(m, key, ("E", "G", "rho"), required=("E", "G", "rho"))
        materials[mname] = Material(mname, r.real(m["E"], key + ".E", positive=True),
                                    r.real(m["G"], key + ".G", positive=True),
                                    r.real(m["rho"], key + ".rho", nonneg=True))
    sections: dict[str, Section] = {}
    for sname, s in r.table(data.get("sections", {}), "sections").items():
        key = f"sections.{sname}"
        s = r.table(s, key)
        r.keys(s, key, ("A", "Iy", "Iz", "J", "Asy", "Asz", "nsm"), required=("A",))
        opt = {k: (r.real(s[k], f"{key}.{k}", positive=True) if k in s else None)
               for k in ("Iy", "Iz", "J", "Asy", "Asz")}
        sections[sname] = Section(sname, r.real(s["A"], key + ".A", positive=True),
                                  nsm=r.real(s.get("nsm", 0.0), key + ".nsm", nonneg=True), **opt)

    def entries(table_name):
        value = data.get(table_name, [])
        if not isinstance(value, list) or not all(isinstance(e, dict) for e in value):
            raise r.error(table_name, f"must be an array of tables ([[{table_name}]])")
        return [(f"{table_name}[{i + 1}]", e) for i, e in enumerate(value)]

    def material_section(e, key):
        if "material" not in e:
            raise r.error(key + ".material", "missing")
        if "section" not in e:
            raise r.error(key + ".section", "missing")
        mat = r.string(e["material"], key + ".material")
        sec = r.string(e["section"], key + ".section")
        if mat not in materials:
            raise r.error(key + ".material", f"unknown material {mat!r}")
        if sec not in sections:
            raise r.error(key + ".section", f"unknown section {sec!r}")
        return materials[mat], sections[sec]

    def member_list(e, key):
        """(key, a, b) for `nodes = [a, b]` or `members = [[a, b], ...]`."""
        if ("nodes" in e) == ("members" in e):
            raise r.error(key, "give either 'nodes = [A, B]' or 'members = [[A, B], ...]'")
        if "nodes" in e:
            pairs = [(key + ".nodes", e["nodes"])]
        else:
            if not isinstance(e["members"], list) or not e["members"]:
                raise r.error(key + ".members", "must be a non-empty list of [A, B] pairs")
            pairs = [(f"{key}.members[{j + 1}]", p) for j, p in enumerate(e["members"])]
        out = []
        for k, p in pairs:
            if not isinstance(p, list) or len(p) != 2:
                raise r.error(k, "must be a pair of node names [A, B]")
            a, b = node_ref(p[0], k + "[1]"), node_ref(p[1], k + "[2]")
            if a == b:
                raise r.error(k, "zero-length element (both ends on the same node)")
            out.append((k, a, b))
        return out

    # beams (divisions create intermediate nodes, named "A>B#k")
    beams: list[Beam] = []
    for key, e in entries("beams"):
        r.keys(e, key, ("name", "nodes", "members", "material", "section", "orientation",
                        "offset_a", "offset_b", "shear", "divisions", "nsm"))
        mat, sec = material_section(e, key)
        for prop in ("Iy", "Iz", "J"):
            if getattr(sec, prop) is None:
                raise r.error(f"sections.{sec.name}.{prop}", f"required by {key} (a beam)")
        shear = r.boolean(e.get("shear", False), key + ".shear")
        if shear and (sec.Asy is None or sec.Asz is None):
            raise r.error(f"sections.{sec.name}", f"Asy and Asz are required by {key} (shear = true)")
        orient_given = "orientation" in e
        orientation = r.vector(e["orientation"], key + ".orientation", 3) if orient_given \
            else np.array([0.0, 0.0, 1.0])
        off_a = r.vector(e.get("offset_a", [0.0, 0.0, 0.0]), key + ".offset_a", 3)
        off_b = r.vector(e.get("offset_b", [0.0, 0.0, 0.0]), key + ".offset_b", 3)
        ndiv = r.integer(e.get("divisions", 1), key + ".divisions", minimum=1)
        nsm = sec.nsm + r.real(e.get("nsm", 0.0), key + ".nsm", nonneg=True)
        for k, a, b in member_list(e, key):
            xa, xb = coords[a] + off_a, coords[b] + off_b
            length = float(np.linalg.norm(xb - xa))
            if length <= 1e-9 * max(1.0, float(np.linalg.norm(xa))):
                raise r.error(k, "zero-length element (flexible length after offsets is 0)")
            ex = (xb - xa) / length
            if np.linalg.norm(np.cross(ex, orientation)) < 1e-6 * np.linalg.norm(orientation):
                raise r.error(key + ".orientation",
                              f"{k}: orientation vector {orientation.tolist()} is parallel to the "
                              "element axis" + ("" if orient_given else
                                                " (default [0, 0, 1]); give 'orientation'"))
            chain = [a]
            for j in range(1, ndiv):
                nm = f"{names[a]}>{names[b]}#{j}"
                if nm in index:
                    raise r.error(k, f"generated node name {nm!r} already exists")
                index[nm] = len(names)
                names.append(nm)
                coords.append(coords[a] + (coords[b] - coords[a]) * j / ndiv)
                chain.append(index[nm])
            chain.append(b)
            for j in range(ndiv):
                beams.append(Beam(k if ndiv == 1 else f"{k}#{j + 1}", chain[j], chain[j + 1], mat, sec,
                                  orientation, off_a if j == 0 else np.zeros(3),
                                  off_b if j == ndiv - 1 else np.zeros(3), shear, nsm))

    trusses: list[Truss] = []
    for key, e in entries("trusses"):
        r.keys(e, key, ("name", "nodes", "members", "material", "section", "nsm"))
        mat, sec = material_section(e, key)
        nsm = sec.nsm + r.real(e.get("nsm", 0.0), key + ".nsm", nonneg=True)
        for k, a, b in member_list(e, key):
            if np.linalg.norm(coords[b] - coords[a]) <= 1e-9:
                raise r.error(k, "zero-length element (coincident nodes)")
            trusses.append(Truss(k, a, b, mat, sec.A, nsm))

    masses: list[Mass] = []
    for key, e in entries("masses"):
        r.keys(e, key, ("name", "node", "m", "inertia", "offset"), required=("node", "m"))
        node = node_ref(e["node"], key + ".node")
        m = r.real(e["m"], key + ".m", positive=True)
        inertia = np.zeros((3, 3))
        if "inertia" in e:
            iv = e["inertia"]
            if isinstance(iv, list) and len(iv) == 3:
                inertia = np.diag(r.vector(iv, key + ".inertia", 3, nonneg=True))
            elif isinstance(iv, list) and len(iv) == 6:
                v = r.vector(iv, key + ".inertia", 6)
                inertia = np.array([[v[0], -v[3], -v[4]], [-v[3], v[1], -v[5]], [-v[4], -v[5], v[2]]])
                if np.linalg.eigvalsh(inertia).min() < -1e-12 * max(1.0, abs(v[:3]).max()):
                    raise r.error(key + ".inertia", "inertia tensor is not positive semi-definite")
            else:
                raise r.error(key + ".inertia", "must be [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]")
        offset = r.vector(e.get("offset", [0.0, 0.0, 0.0]), key + ".offset", 3)
        masses.append(Mass(key, node, m, inertia, offset))

    springs: list[Spring] = []
    for key, e in entries("springs"):
        r.keys(e, key, ("name", "nodes", "k", "c", "at"), required=("nodes",))
        nv = e["nodes"]
        if not isinstance(nv, list) or len(nv) != 2:
            raise r.error(key + ".nodes", f"must be [A, B] or [A, \"{GROUND}\"]")
        a = node_ref(nv[0], key + ".nodes[1]", allow_ground=True)
        b = node_ref(nv[1], key + ".nodes[2]", allow_ground=True)
        if a is None and b is None:
            raise r.error(key + ".nodes", "a spring cannot connect ground to ground")
        if a is None:
            a, b = b, None
        if a == b:
            raise r.error(key + ".nodes", "both ends on the same node")
        if "k" not in e and "c" not in e:
            raise r.error(key, "give k (stiffness) and/or c (damping)")
        k = r.vector(e.get("k", [0.0] * 6), key + ".k", 6, nonneg=True)
        c = r.vector(e.get("c", [0.0] * 6), key + ".c", 6, nonneg=True)
        default_at = coords[a] if b is None else 0.5 * (coords[a] + coords[b])
        at = r.vector(e["at"], key + ".at", 3) if "at" in e else default_at
        springs.append(Spring(key, a, b, k, c, at))

    links: list[RigidLink] = []
    slave_of: dict[int, str] = {}
    for key, e in entries("rigid_links"):
        r.keys(e, key, ("name", "master", "slaves"), required=("master", "slaves"))
        master = node_ref(e["master"], key + ".master")
        sv = e["slaves"]
        if not isinstance(sv, list) or not sv:
            raise r.error(key + ".slaves", "must be a non-empty list of node names")
        slaves = tuple(node_ref(s, f"{key}.slaves[{j + 1}]") for j, s in enumerate(sv))
        for j, s in enumerate(slaves):
            if s == master:
                raise r.error(f"{key}.slaves[{j + 1}]", "a node cannot be its own master")
            if s in slave_of:
                raise r.error(f"{key}.slaves[{j + 1}]",
                              f"node {names[s]!r} is already a slave in {slave_of[s]}")
            slave_of[s] = key
        links.append(RigidLink(key, master, slaves))
    for link in links:
        if link.master in slave_of:
            raise r.error(link.key + ".master", f"master node {names[link.master]!r} is a slave in "
                          f"{slave_of[link.master]}; chain links through one master")
    if junction in slave_of:
        raise r.error("airframe.junction", f"junction node is a rigid-link slave ({slave_of[junction]})")

    supports: list[Support] = []
    for key, e in entries("supports"):
        r.keys(e, key, ("name", "node", "dofs"), required=("node",))
        node = node_ref(e["node"], key + ".node")
        if node in slave_of:
            raise r.error(key + ".node", f"node is a rigid-link slave ({slave_of[node]}); support its master")
        dv = e.get("dofs", list(DOF_NAMES))
        if not isinstance(dv, list) or not dv:
            raise r.error(key + ".dofs", f"must be a non-empty list drawn from {', '.join(DOF_NAMES)}")
        dofs = []
        for j, d in enumerate(dv):
            d = r.string(d, f"{key}.dofs[{j + 1}]", DOF_NAMES)
            dofs.append(DOF_NAMES.index(d))
        supports.append(Support(key, node, tuple(sorted(set(dofs)))))

    damping = Damping()
    if "damping" in data:
        d = r.table(data["damping"], "damping")
        r.keys(d, "damping", ("model", "alpha", "beta", "ratio", "modes"), required=("model",))
        model = r.string(d["model"], "damping.model", ("none", "rayleigh", "modal"))
        allowed = {"none": (), "rayleigh": ("alpha", "beta"), "modal": ("ratio", "modes")}[model]
        for k in d:
            if k != "model" and k not in allowed:
                raise r.error(f"damping.{k}", f"not used by damping model {model!r}")
        damping = Damping(model,
                          alpha=r.real(d.get("alpha", 0.0), "damping.alpha", nonneg=True),
                          beta=r.real(d.get("beta", 0.0), "damping.beta", nonneg=True),
                          ratio=r.real(d.get("ratio", 0.0), "damping.ratio", nonneg=True),
                          modes=r.integer(d.get("modes", 30), "damping.modes", minimum=1))
        if model == "modal" and damping.ratio >= 1:
            raise r.error("damping.ratio", f"must be < 1, got {damping.ratio:g}")

    stations: dict[str, int] = {}
    for sname, nv in r.table(data.get("stations", {}), "stations").items():
        key = f"stations.{sname}"
        if not _NAME_RE.match(sname):
            raise r.error(key, "station names use letters, digits and '_' (they become FMU variable names)")
        stations[sname] = node_ref(nv, key)

    return Airframe(file=file, name=name, description=description, node_names=names,
                    coords=np.array(coords, dtype=float).reshape(-1, 3), junction=junction,
                    stations=stations, mass_matrix=mass_matrix, trim_frequency=trim_frequency,
                    materials=materials, sections=sections, beams=beams, trusses=trusses,
                    masses=masses, springs=springs, rigid_links=links, supports=supports,
                    damping=damping)
