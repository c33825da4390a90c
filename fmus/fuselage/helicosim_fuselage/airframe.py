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

Every problem raises the shared `InputError(file, key, message)` with a dotted key such
as "springs[2].k" (array entries are numbered from 1, as a user counts them). There is
one reader per table (`read_nodes`, `read_beams`, ...); the checks they share (value
types and ranges, unknown and missing keys, node references) are the `_Reader` methods.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .fmi import InputError, toml_input

GROUND = "ground"                       # reserved node name: the fixed ground
DOF_NAMES = ("x", "y", "z", "rx", "ry", "rz")
# Hz: bandwidth of the free-free trim controller (model.py), transient only (its revolution
# average keeps it out of every rotor harmonic). With the average's half-revolution lag a
# scalar model of the loop is stable for 0.1-0.4 Hz from 190 to 570 rpm (docs/fuselage.md).
TRIM_FREQUENCY = 0.3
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
    trim_frequency: float = TRIM_FREQUENCY  # Hz, free-free transient trim (see model.py)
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


# --------------------------------------------------------------------------- shared checks

class _Reader:
    """The checks every table reader uses, each raising InputError(file, key, message):
    value types (number, finite, > 0 / >= 0, integer, string, boolean, vector), unknown
    and missing keys, the shapes of the tables, and node references (the node table is
    held here once `read_nodes` has filled it; beam divisions add generated nodes)."""

    def __init__(self, file: str):
        self.file = file
        self.names: list[str] = []          # node names, in index order
        self.coords: list[np.ndarray] = []  # node positions [m]
        self.index: dict[str, int] = {}     # node name -> index

    def error(self, key, message):
        return InputError(self.file, key, message)

    # structure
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

    def subtables(self, data: dict, name: str, allowed, required=()):
        """(key, sub name, table) of each [NAME.SUB] table, its keys checked."""
        for sub, tbl in self.table(data.get(name, {}), name).items():
            key = f"{name}.{sub}"
            tbl = self.table(tbl, key)
            self.keys(tbl, key, allowed, required)
            yield key, sub, tbl

    def entries(self, data: dict, name: str, allowed, required=()):
        """(key "NAME[i]", entry) of each [[NAME]] entry (numbered from 1), its keys checked."""
        value = data.get(name, [])
        if not isinstance(value, list) or not all(isinstance(e, dict) for e in value):
            raise self.error(name, f"must be an array of tables ([[{name}]])")
        for i, e in enumerate(value):
            key = f"{name}[{i + 1}]"
            self.keys(e, key, allowed, required)
            yield key, e

    # values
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

    # node references
    def node(self, value, key, allow_ground=False) -> int | None:
        """Index of the node named by `value` (None for "ground" when allowed)."""
        nm = self.string(value, key)
        if allow_ground and nm == GROUND:
            return None
        if nm not in self.index:
            raise self.error(key, f"unknown node {nm!r}")
        return self.index[nm]

    def add_node(self, name: str, xyz: np.ndarray) -> int:
        self.index[name] = len(self.names)
        self.names.append(name)
        self.coords.append(xyz)
        return self.index[name]

    def node_pair(self, value, key) -> tuple[int, int]:
        """[A, B] of an element: two different existing nodes."""
        if not isinstance(value, list) or len(value) != 2:
            raise self.error(key, "must be a pair of node names [A, B]")
        a, b = self.node(value[0], key + "[1]"), self.node(value[1], key + "[2]")
        if a == b:
            raise self.error(key, "zero-length element (both ends on the same node)")
        return a, b


def _join(key, sub):
    return f"{key}.{sub}" if key else sub


def _tname(v):
    return {bool: "boolean", int: "integer", float: "number", str: "string",
            list: "list", dict: "table"}.get(type(v), type(v).__name__)


ZERO3 = [0.0, 0.0, 0.0]


# --------------------------------------------------------------------------- table readers

TOP_LEVEL = ("airframe", "nodes", "materials", "sections", "beams", "trusses", "masses",
             "springs", "rigid_links", "supports", "damping", "stations")


def read_head(r: _Reader, data: dict, file: str) -> dict:
    """[airframe] without the junction (read once the nodes are known)."""
    head = r.table(data["airframe"], "airframe")
    r.keys(head, "airframe", ("name", "description", "junction", "mass_matrix", "trim_frequency"),
           required=("junction",))
    return {"name": r.string(head.get("name", Path(file).stem), "airframe.name"),
            "description": r.string(head.get("description", ""), "airframe.description"),
            "mass_matrix": r.string(head.get("mass_matrix", "consistent"), "airframe.mass_matrix",
                                    ("consistent", "lumped")),
            "trim_frequency": r.real(head.get("trim_frequency", TRIM_FREQUENCY), "airframe.trim_frequency",
                                     positive=True)}


def read_nodes(r: _Reader, data: dict) -> None:
    """[nodes] NAME = [x, y, z] into the reader's node table."""
    nodes = r.table(data["nodes"], "nodes")
    if not nodes:
        raise r.error("nodes", "no nodes given")
    for name, xyz in nodes.items():
        key = f"nodes.{name}"
        if name == GROUND:
            raise r.error(key, f"'{GROUND}' is reserved for the fixed ground")
        if not _NODE_RE.match(name):
            raise r.error(key, "node names use letters, digits, '_' and '-'")
        r.add_node(name, r.vector(xyz, key, 3))


def read_materials(r: _Reader, data: dict) -> dict[str, Material]:
    return {name: Material(name, r.real(m["E"], key + ".E", positive=True),
                           r.real(m["G"], key + ".G", positive=True),
                           r.real(m["rho"], key + ".rho", nonneg=True))
            for key, name, m in r.subtables(data, "materials", ("E", "G", "rho"),
                                            required=("E", "G", "rho"))}


def read_sections(r: _Reader, data: dict) -> dict[str, Section]:
    sections = {}
    for key, name, s in r.subtables(data, "sections", ("A", "Iy", "Iz", "J", "Asy", "Asz", "nsm"),
                                    required=("A",)):
        opt = {k: (r.real(s[k], f"{key}.{k}", positive=True) if k in s else None)
               for k in ("Iy", "Iz", "J", "Asy", "Asz")}
        sections[name] = Section(name, r.real(s["A"], key + ".A", positive=True),
                                 nsm=r.real(s.get("nsm", 0.0), key + ".nsm", nonneg=True), **opt)
    return sections


def _material_section(r: _Reader, e: dict, key: str, materials, sections):
    """The material and section an element entry names (beams, trusses)."""
    for k in ("material", "section"):
        if k not in e:
            raise r.error(f"{key}.{k}", "missing")
    mat = r.string(e["material"], key + ".material")
    sec = r.string(e["section"], key + ".section")
    if mat not in materials:
        raise r.error(key + ".material", f"unknown material {mat!r}")
    if sec not in sections:
        raise r.error(key + ".section", f"unknown section {sec!r}")
    return materials[mat], sections[sec]


def _members(r: _Reader, e: dict, key: str):
    """(key, a, b) of each element of an entry: `nodes = [a, b]` or `members = [[a, b], ...]`."""
    if ("nodes" in e) == ("members" in e):
        raise r.error(key, "give either 'nodes = [A, B]' or 'members = [[A, B], ...]'")
    if "nodes" in e:
        pairs = [(key + ".nodes", e["nodes"])]
    else:
        if not isinstance(e["members"], list) or not e["members"]:
            raise r.error(key + ".members", "must be a non-empty list of [A, B] pairs")
        pairs = [(f"{key}.members[{j + 1}]", p) for j, p in enumerate(e["members"])]
    return [(k, *r.node_pair(p, k)) for k, p in pairs]


def _entry_nsm(r: _Reader, e: dict, key: str, sec: Section) -> float:
    """Non-structural mass per length of an element entry: its section's plus its own."""
    return sec.nsm + r.real(e.get("nsm", 0.0), key + ".nsm", nonneg=True)


def read_beams(r: _Reader, data: dict, materials, sections) -> list[Beam]:
    """[[beams]]; `divisions` creates intermediate nodes, named "A>B#k"."""
    beams: list[Beam] = []
    for key, e in r.entries(data, "beams", ("name", "nodes", "members", "material", "section",
                                            "orientation", "offset_a", "offset_b", "shear",
                                            "divisions", "nsm")):
        mat, sec = _material_section(r, e, key, materials, sections)
        for prop in ("Iy", "Iz", "J"):
            if getattr(sec, prop) is None:
                raise r.error(f"sections.{sec.name}.{prop}", f"required by {key} (a beam)")
        shear = r.boolean(e.get("shear", False), key + ".shear")
        if shear and (sec.Asy is None or sec.Asz is None):
            raise r.error(f"sections.{sec.name}", f"Asy and Asz are required by {key} (shear = true)")
        orient_given = "orientation" in e
        orientation = r.vector(e["orientation"], key + ".orientation", 3) if orient_given \
            else np.array([0.0, 0.0, 1.0])
        off_a = r.vector(e.get("offset_a", ZERO3), key + ".offset_a", 3)
        off_b = r.vector(e.get("offset_b", ZERO3), key + ".offset_b", 3)
        ndiv = r.integer(e.get("divisions", 1), key + ".divisions", minimum=1)
        nsm = _entry_nsm(r, e, key, sec)
        for k, a, b in _members(r, e, key):
            xa, xb = r.coords[a] + off_a, r.coords[b] + off_b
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
                nm = f"{r.names[a]}>{r.names[b]}#{j}"
                if nm in r.index:
                    raise r.error(k, f"generated node name {nm!r} already exists")
                chain.append(r.add_node(nm, r.coords[a] + (r.coords[b] - r.coords[a]) * j / ndiv))
            chain.append(b)
            for j in range(ndiv):
                beams.append(Beam(k if ndiv == 1 else f"{k}#{j + 1}", chain[j], chain[j + 1], mat, sec,
                                  orientation, off_a if j == 0 else np.zeros(3),
                                  off_b if j == ndiv - 1 else np.zeros(3), shear, nsm))
    return beams


def read_trusses(r: _Reader, data: dict, materials, sections) -> list[Truss]:
    trusses: list[Truss] = []
    for key, e in r.entries(data, "trusses", ("name", "nodes", "members", "material", "section", "nsm")):
        mat, sec = _material_section(r, e, key, materials, sections)
        nsm = _entry_nsm(r, e, key, sec)
        for k, a, b in _members(r, e, key):
            if np.linalg.norm(r.coords[b] - r.coords[a]) <= 1e-9:
                raise r.error(k, "zero-length element (coincident nodes)")
            trusses.append(Truss(k, a, b, mat, sec.A, nsm))
    return trusses


def _inertia(r: _Reader, iv, key: str) -> np.ndarray:
    """[Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] -> 3x3 tensor (positive semi-definite)."""
    if isinstance(iv, list) and len(iv) == 3:
        return np.diag(r.vector(iv, key, 3, nonneg=True))
    if isinstance(iv, list) and len(iv) == 6:
        v = r.vector(iv, key, 6)
        inertia = np.array([[v[0], -v[3], -v[4]], [-v[3], v[1], -v[5]], [-v[4], -v[5], v[2]]])
        if np.linalg.eigvalsh(inertia).min() < -1e-12 * max(1.0, abs(v[:3]).max()):
            raise r.error(key, "inertia tensor is not positive semi-definite")
        return inertia
    raise r.error(key, "must be [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]")


def read_masses(r: _Reader, data: dict) -> list[Mass]:
    masses: list[Mass] = []
    for key, e in r.entries(data, "masses", ("name", "node", "m", "inertia", "offset"),
                            required=("node", "m")):
        node = r.node(e["node"], key + ".node")
        m = r.real(e["m"], key + ".m", positive=True)
        inertia = _inertia(r, e["inertia"], key + ".inertia") if "inertia" in e else np.zeros((3, 3))
        offset = r.vector(e.get("offset", ZERO3), key + ".offset", 3)
        masses.append(Mass(key, node, m, inertia, offset))
    return masses


def read_springs(r: _Reader, data: dict) -> list[Spring]:
    springs: list[Spring] = []
    for key, e in r.entries(data, "springs", ("name", "nodes", "k", "c", "at"), required=("nodes",)):
        nv = e["nodes"]
        if not isinstance(nv, list) or len(nv) != 2:
            raise r.error(key + ".nodes", f"must be [A, B] or [A, \"{GROUND}\"]")
        a = r.node(nv[0], key + ".nodes[1]", allow_ground=True)
        b = r.node(nv[1], key + ".nodes[2]", allow_ground=True)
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
        default_at = r.coords[a] if b is None else 0.5 * (r.coords[a] + r.coords[b])
        at = r.vector(e["at"], key + ".at", 3) if "at" in e else default_at
        springs.append(Spring(key, a, b, k, c, at))
    return springs


def read_rigid_links(r: _Reader, data: dict) -> tuple[list[RigidLink], dict[int, str]]:
    """[[rigid_links]] and slave node -> the link that owns it (a node is slave once, and
    no master is a slave: links are not chained)."""
    links: list[RigidLink] = []
    slave_of: dict[int, str] = {}
    for key, e in r.entries(data, "rigid_links", ("name", "master", "slaves"),
                            required=("master", "slaves")):
        master = r.node(e["master"], key + ".master")
        sv = e["slaves"]
        if not isinstance(sv, list) or not sv:
            raise r.error(key + ".slaves", "must be a non-empty list of node names")
        slaves = tuple(r.node(s, f"{key}.slaves[{j + 1}]") for j, s in enumerate(sv))
        for j, s in enumerate(slaves):
            if s == master:
                raise r.error(f"{key}.slaves[{j + 1}]", "a node cannot be its own master")
            if s in slave_of:
                raise r.error(f"{key}.slaves[{j + 1}]",
                              f"node {r.names[s]!r} is already a slave in {slave_of[s]}")
            slave_of[s] = key
        links.append(RigidLink(key, master, slaves))
    for link in links:
        if link.master in slave_of:
            raise r.error(link.key + ".master", f"master node {r.names[link.master]!r} is a slave in "
                          f"{slave_of[link.master]}; chain links through one master")
    return links, slave_of


def read_supports(r: _Reader, data: dict, slave_of: dict[int, str]) -> list[Support]:
    supports: list[Support] = []
    for key, e in r.entries(data, "supports", ("name", "node", "dofs"), required=("node",)):
        node = r.node(e["node"], key + ".node")
        if node in slave_of:
            raise r.error(key + ".node", f"node is a rigid-link slave ({slave_of[node]}); support its master")
        dv = e.get("dofs", list(DOF_NAMES))
        if not isinstance(dv, list) or not dv:
            raise r.error(key + ".dofs", f"must be a non-empty list drawn from {', '.join(DOF_NAMES)}")
        dofs = {DOF_NAMES.index(r.string(d, f"{key}.dofs[{j + 1}]", DOF_NAMES)) for j, d in enumerate(dv)}
        supports.append(Support(key, node, tuple(sorted(dofs))))
    return supports


DAMPING_KEYS = {"none": (), "rayleigh": ("alpha", "beta"), "modal": ("ratio", "modes")}


def read_damping(r: _Reader, data: dict) -> Damping:
    if "damping" not in data:
        return Damping()
    d = r.table(data["damping"], "damping")
    r.keys(d, "damping", ("model", "alpha", "beta", "ratio", "modes"), required=("model",))
    model = r.string(d["model"], "damping.model", tuple(DAMPING_KEYS))
    for k in d:
        if k != "model" and k not in DAMPING_KEYS[model]:
            raise r.error(f"damping.{k}", f"not used by damping model {model!r}")
    damping = Damping(model,
                      alpha=r.real(d.get("alpha", 0.0), "damping.alpha", nonneg=True),
                      beta=r.real(d.get("beta", 0.0), "damping.beta", nonneg=True),
                      ratio=r.real(d.get("ratio", 0.0), "damping.ratio", nonneg=True),
                      modes=r.integer(d.get("modes", 30), "damping.modes", minimum=1))
    if model == "modal" and damping.ratio >= 1:
        raise r.error("damping.ratio", f"must be < 1, got {damping.ratio:g}")
    return damping


def read_stations(r: _Reader, data: dict) -> dict[str, int]:
    stations: dict[str, int] = {}
    for name, node in r.table(data.get("stations", {}), "stations").items():
        key = f"stations.{name}"
        if not _NAME_RE.match(name):
            raise r.error(key, "station names use letters, digits and '_' (they become FMU variable names)")
        stations[name] = r.node(node, key)
    return stations


# --------------------------------------------------------------------------- parsing

def load_airframe(path) -> Airframe:
    """Read and validate an airframe TOML file."""
    path = Path(path)
    return parse_airframe(toml_input.read_text(path), str(path))


def parse_airframe(text: str, file: str = "<string>") -> Airframe:
    """Parse and validate airframe TOML text; `file` names it in error messages. The
    tables are read in a fixed order (the first problem found is the one reported)."""
    data = toml_input.loads(text, file)
    r = _Reader(file)
    r.keys(data, "", TOP_LEVEL, required=("airframe", "nodes"))
    head = read_head(r, data, file)
    read_nodes(r, data)
    junction = r.node(data["airframe"]["junction"], "airframe.junction")
    materials = read_materials(r, data)
    sections = read_sections(r, data)
    beams = read_beams(r, data, materials, sections)
    trusses = read_trusses(r, data, materials, sections)
    masses = read_masses(r, data)
    springs = read_springs(r, data)
    links, slave_of = read_rigid_links(r, data)
    if junction in slave_of:
        raise r.error("airframe.junction", f"junction node is a rigid-link slave ({slave_of[junction]})")
    supports = read_supports(r, data, slave_of)
    damping = read_damping(r, data)
    stations = read_stations(r, data)
    return Airframe(file=file, node_names=r.names,
                    coords=np.array(r.coords, dtype=float).reshape(-1, 3), junction=junction,
                    stations=stations, materials=materials, sections=sections, beams=beams,
                    trusses=trusses, masses=masses, springs=springs, rigid_links=links,
                    supports=supports, damping=damping, **head)
