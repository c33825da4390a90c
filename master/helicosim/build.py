"""Build the rotor and fuselage FMUs with pythonfmu (``cosim build``).

pythonfmu runs every FMU's Python code inside the host interpreter, and two FMUs
whose modules share a name silently run the first one's code (also after a
rebuild in the same process). Each FMU therefore gets its physics package copied
under a content-hashed name (``helicosim_rotor_<hash>``), with the shared FMI package
(helicosim_fmi: contract names, Fourier layout, schema, input error, slave state) copied
inside it as the subpackage ``_fmi`` (reached through the package's ``fmi`` module), so
every FMU is self-contained; and a generated slave
script ``HelicosimRotor_<hash>.py`` whose class subclasses the package's slave.
The hash covers the package sources, the shared package, the airframe file and the pythonfmu
version, so a changed source or airframe always yields a new module name and
stale code can never run. An FMU on disk is reused only when its
modelIdentifier carries the current hash.

Builds run in a subprocess, so the calling process never imports the packages
under their FMU names.

The FMU's linux64 binary is helicosim's own FMI 2.0 wrapper (fmus/native/fmi2_python.c
with the bootstrap boot.py compiled in), built here with the system C compiler and cached
by source hash, in place of pythonfmu 0.7's libpythonfmu-export.so (whose reference-count
and lifetime errors docs/fmi-tools.md lists). resources/python_env.json records the
interpreter the FMU was built with. Without a C compiler (or with
HELICOSIM_FMU_LOADER=pythonfmu) the FMU keeps pythonfmu's loader, with a warning. The
win64 binary is always pythonfmu's.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

ROOT = Path(__file__).resolve().parents[2]
ROTOR_DIR = ROOT / "fmus" / "rotor"
FUSELAGE_DIR = ROOT / "fmus" / "fuselage"
SHARED_DIR = ROOT / "fmus" / "common" / "helicosim_fmi"   # bundled into every FMU as <package>._fmi
SHARED_NAME = "_fmi"
DEFAULT_OUTDIR = Path("build") / "fmus"
HASH_LENGTH = 12
NATIVE_DIR = ROOT / "fmus" / "native"          # helicosim's FMI 2.0 wrapper (C) and its bootstrap
NATIVE_SOURCES = ("fmi2_python.c", "boot.py")
LOADER_ENV = "HELICOSIM_FMU_LOADER"             # "native" (default) or "pythonfmu"
REQUIRED_PACKAGES = ("numpy", "scipy")          # what the slaves import (python_env.json)


class BuildError(RuntimeError):
    """pythonfmu failed; the message carries its output."""


@dataclass(frozen=True)
class _FmuKind:
    package_dir: Path      # the physics package folder (copied under a hashed name)
    package: str           # its import name in the source tree
    base_class: str        # slave base class in <package>.fmu_slave
    model_prefix: str      # FMU model name prefix
    documentation: Path    # folder copied to the FMU's documentation/
    # the slave has get_directional_derivative (the native loader forwards
    # fmi2GetDirectionalDerivative to it; modelDescription providesDirectionalDerivative)
    directional_derivative: bool = False


ROTOR = _FmuKind(ROTOR_DIR / "helicosim_rotor", "helicosim_rotor", "RotorSlave",
                 "HelicosimRotor", ROTOR_DIR / "documentation", directional_derivative=True)
FUSELAGE = _FmuKind(FUSELAGE_DIR / "helicosim_fuselage", "helicosim_fuselage",
                    "FuselageSlave", "HelicosimFuselage", FUSELAGE_DIR / "documentation")


def _source_files(package_dir: Path) -> list[Path]:
    return sorted(p for p in package_dir.rglob("*")
                  if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc")


def _pythonfmu_version() -> str:
    try:
        from importlib.metadata import version
        return version("pythonfmu")
    except Exception:  # pragma: no cover - pythonfmu missing is reported by the build
        return "unknown"


def content_hash(kind: _FmuKind, airframe: Path | None = None) -> str:
    h = hashlib.sha256()
    h.update(b"helicosim-fmu-v1\0" + kind.model_prefix.encode() + b"\0")
    h.update(_pythonfmu_version().encode() + b"\0")
    h.update(Path(__file__).read_bytes())
    h.update(loader().encode() + b"\0")
    if loader() == "native":
        for name in NATIVE_SOURCES:
            h.update((NATIVE_DIR / name).read_bytes() + b"\0")
    for folder in (kind.package_dir, SHARED_DIR):
        for path in _source_files(folder):
            h.update(str(path.relative_to(folder)).encode() + b"\0")
            h.update(path.read_bytes() + b"\0")
    if kind.documentation.is_dir():
        for path in _source_files(kind.documentation):
            h.update(path.read_bytes())
    if airframe is not None:
        h.update(b"airframe\0" + airframe.read_bytes())
    return h.hexdigest()[:HASH_LENGTH]


def loader() -> str:
    """The FMU's linux64 loader: "native" (helicosim's wrapper, needs a C compiler) or
    "pythonfmu" (pythonfmu's own; chosen by HELICOSIM_FMU_LOADER or when no compiler)."""
    want = os.environ.get(LOADER_ENV, "native").strip().lower() or "native"
    if want not in ("native", "pythonfmu"):
        raise ValueError(f"{LOADER_ENV}={want!r}: expected 'native' or 'pythonfmu'")
    if want == "native" and _compiler() is None:
        return "pythonfmu"
    return want


def _compiler() -> str | None:
    return shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")


def libpython() -> str:
    """The shared libpython of this interpreter ("" if it is linked statically)."""
    names = [sysconfig.get_config_var("INSTSONAME"), sysconfig.get_config_var("LDLIBRARY")]
    folders = [sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LIBPL"),
               os.path.join(sys.base_prefix, "lib")]
    multiarch = sysconfig.get_config_var("MULTIARCH")
    if multiarch and sysconfig.get_config_var("LIBDIR"):
        folders.append(os.path.join(sysconfig.get_config_var("LIBDIR"), multiarch))
    for name in names:
        if not name or not name.endswith((".so", ".so.1.0")) and ".so." not in name:
            continue
        for folder in folders:
            if folder and os.path.isfile(os.path.join(folder, name)):
                return os.path.realpath(os.path.join(folder, name))
    return ""


def python_env() -> dict:
    """What resources/python_env.json records: the building interpreter and its packages."""
    import site
    paths = sysconfig.get_paths()
    sp = []
    for p in [paths.get("purelib"), paths.get("platlib")] + list(site.getsitepackages()):
        if p and p not in sp and os.path.isdir(p):
            sp.append(p)
    return {"executable": sys.executable, "prefix": sys.prefix, "base_prefix": sys.base_prefix,
            "version": list(sys.version_info[:3]), "site_packages": sp, "libpython": libpython(),
            "python_home": sys.base_prefix,
            "requires": list(REQUIRED_PACKAGES),
            "override": {"site_packages": "HELICOSIM_FMU_SITE_PACKAGES",
                         "libpython": "HELICOSIM_FMU_LIBPYTHON",
                         "python_home": "HELICOSIM_FMU_PYTHONHOME"}}


def _c_string(text: str) -> str:
    out = []
    for line in text.splitlines(keepends=True):
        chunk = "".join(c if (32 <= ord(c) < 127 and c not in '"\\?') else
                        "".join(f"\\{b:03o}" for b in c.encode("utf-8")) for c in line)
        out.append(f'"{chunk}"')
    return "\n".join(out) or '""'


def native_wrapper(cache_dir: str | os.PathLike) -> Path:
    """Compile helicosim's FMI 2.0 wrapper (cached in `cache_dir` by the hash of its
    sources, the compiler and the recorded libpython). Raises BuildError on failure."""
    cc = _compiler()
    if cc is None:
        raise BuildError("no C compiler (cc or gcc) found")
    lib = libpython()
    h = hashlib.sha256(b"helicosim-native-v1\0" + cc.encode() + b"\0" + lib.encode() + b"\0"
                       + sys.base_prefix.encode() + b"\0")
    for name in NATIVE_SOURCES:
        h.update((NATIVE_DIR / name).read_bytes() + b"\0")
    out = Path(cache_dir) / f"fmi2_python-{h.hexdigest()[:HASH_LENGTH]}.so"
    if out.is_file():
        return out
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="helicosim_native_") as tmp:
        header = Path(tmp) / "boot.h"
        header.write_text("/* generated by helicosim.build */\n"
                          f"#define HELICOSIM_LIBPYTHON {_c_string(lib)}\n"
                          f"#define HELICOSIM_PYTHONHOME {_c_string(sys.base_prefix if lib else '')}\n"
                          "static const char HELICOSIM_BOOT[] =\n"
                          f"{_c_string((NATIVE_DIR / 'boot.py').read_text(encoding='utf-8'))};\n",
                          encoding="ascii")
        so = Path(tmp) / "wrapper.so"
        cmd = [cc, "-shared", "-fPIC", "-O2", "-Wall", "-fvisibility=hidden",
               "-Wl,-z,nodelete", "-Wl,--no-undefined", f"-I{tmp}",
               str(NATIVE_DIR / "fmi2_python.c"), "-o", str(so), "-ldl", "-lpthread"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0 or not so.is_file():
            raise BuildError(f"compiling the FMI wrapper failed ({' '.join(cmd)}):\n"
                             f"{proc.stdout}\n{proc.stderr}".strip())
        partial = out.with_suffix(".so.partial")
        shutil.copy2(so, partial)
        os.replace(partial, out)
    return out


def _provide_directional_derivative(xml: bytes) -> bytes:
    """modelDescription.xml with providesDirectionalDerivative="true" on <CoSimulation>."""
    text = xml.decode("utf-8")
    if "providesDirectionalDerivative" not in text:
        text = text.replace("<CoSimulation ", '<CoSimulation providesDirectionalDerivative="true" ', 1)
    return text.encode("utf-8")


def _bytecode(member: str, source: bytes, scratch: Path) -> tuple[str, bytes] | None:
    """(zip name, bytes) of the hash-checked bytecode of the FMU's Python file `member`
    (PEP 552), for this interpreter's version, or None when it does not compile.

    An FMU is unzipped into a new folder for every instance, so without bytecode in the FMU
    the first instance in a process compiled the FMU's Python package from source (0.18 s of
    a `cosim run`, measured with cProfile). The bytecode is checked against a hash of the
    source, not its mtime (unzipping does not keep mtimes), so it is used exactly when the
    source is the one it was compiled from, and deterministic (no timestamp: the same
    sources give the same FMU). Another Python version looks for its own cache tag and
    compiles from source as before."""
    import importlib.util
    import py_compile
    src = scratch / "source.py"
    out = scratch / "source.pyc"
    src.write_bytes(source)
    try:
        py_compile.compile(str(src), cfile=str(out), dfile=member, doraise=True,
                           invalidation_mode=py_compile.PycInvalidationMode.CHECKED_HASH)
    except py_compile.PyCompileError:
        return None
    return importlib.util.cache_from_source(member), out.read_bytes()


def _repack(built: Path, name: str, wrapper: Path | None, env: dict,
            directional_derivative: bool = False) -> None:
    """Replace the linux64 binary by `wrapper` (if given), add resources/python_env.json and
    the bytecode of every Python file under resources/ (_bytecode); with the native
    wrapper, declare the slave's directional derivatives."""
    target = f"binaries/linux64/{name}.so"
    repacked = built.with_suffix(".repack")
    with zipfile.ZipFile(built) as src, zipfile.ZipFile(repacked, "w", zipfile.ZIP_DEFLATED) as dst, \
            tempfile.TemporaryDirectory(prefix="helicosim_pyc_") as scratch:
        members = set(src.namelist())
        for item in src.infolist():
            if wrapper is not None and item.filename == target:
                continue
            if item.filename == "resources/python_env.json":
                continue
            if "__pycache__/" in item.filename or item.filename.endswith(".pyc"):
                continue      # written below, from the sources, for this interpreter
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml" and wrapper is not None and directional_derivative:
                data = _provide_directional_derivative(data)
            dst.writestr(item, data)
            if item.filename.startswith("resources/") and item.filename.endswith(".py"):
                pyc = _bytecode(item.filename, data, Path(scratch))
                if pyc is not None and pyc[0] not in members:
                    info = zipfile.ZipInfo(pyc[0], date_time=(2020, 1, 1, 0, 0, 0))
                    info.external_attr = 0o644 << 16
                    info.compress_type = zipfile.ZIP_DEFLATED
                    dst.writestr(info, pyc[1])
        if wrapper is not None:
            info = zipfile.ZipInfo(target, date_time=(2020, 1, 1, 0, 0, 0))
            info.external_attr = 0o755 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            dst.writestr(info, wrapper.read_bytes())
        dst.writestr("resources/python_env.json", json.dumps(env, indent=2) + "\n")
    os.replace(repacked, built)


def model_identifier(fmu: Path) -> str | None:
    """The modelIdentifier of an FMU on disk, or None if it is not a readable FMU.
    Parses only up to the CoSimulation element, which FMI 2.0 puts before the variables:
    the whole 0.9 MB modelDescription of the rotor took about 60 ms at every reuse check,
    this takes under 1 ms (docs/performance.md#start-up)."""
    try:
        with zipfile.ZipFile(fmu) as z, z.open("modelDescription.xml") as f:
            for _event, element in ElementTree.iterparse(f, events=("start",)):
                if element.tag == "CoSimulation":
                    return element.get("modelIdentifier")
    except (OSError, KeyError, zipfile.BadZipFile, ElementTree.ParseError):
        return None
    return None


def _build(kind: _FmuKind, dest: Path, airframe: Path | None, precheck=None) -> Path:
    digest = content_hash(kind, airframe)
    name = f"{kind.model_prefix}_{digest}"
    if dest.exists() and model_identifier(dest) == name:
        return dest
    if precheck is not None:
        precheck()
    dest.parent.mkdir(parents=True, exist_ok=True)
    wrapper = None
    if loader() == "native":
        wrapper = native_wrapper(dest.parent / ".native")
    elif os.environ.get(LOADER_ENV, "native").strip().lower() != "pythonfmu":
        warnings.warn(f"{dest.name}: no C compiler found, the FMU uses pythonfmu 0.7's loader, "
                      "which can abort the host process at exit (docs/fmi-tools.md)", stacklevel=3)
    with tempfile.TemporaryDirectory(prefix="helicosim_build_") as tmp:
        tmp = Path(tmp)
        pkg = f"{kind.package}_{digest}"
        ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
        shutil.copytree(kind.package_dir, tmp / pkg, ignore=ignore)
        shutil.copytree(SHARED_DIR, tmp / pkg / SHARED_NAME, ignore=ignore)
        project_files = [str(tmp / pkg)]
        if airframe is not None:
            shutil.copy2(airframe, tmp / "airframe.toml")
            project_files.append(str(tmp / "airframe.toml"))
        script = tmp / f"{name}.py"
        script.write_text(
            f'"""FMU slave generated by helicosim.build (content hash {digest})."""\n'
            f"from {pkg}.fmu_slave import {kind.base_class}\n\n"
            "# pythonfmu 0.7's loader (findClass) re-executes this script in this module's\n"
            "# namespace at every instantiation and then releases one reference to the\n"
            "# namespace that it never took (Py_DECREF on the borrowed PyModule_GetDict):\n"
            "# without a compensating, never-released reference per execution the namespace\n"
            "# is freed while in use (second instance fails, or the heap is corrupted at exit).\n"
            "# helicosim's own wrapper (linux64; fmus/native) imports the script once and\n"
            "# does not do that: it lists the module in sys._helicosim_native_loader.\n"
            "import sys as _sys\n"
            "if __name__ not in getattr(_sys, '_helicosim_native_loader', ()):\n"
            "    import ctypes as _ctypes\n"
            "    _ctypes.pythonapi.Py_IncRef(_ctypes.py_object(globals()))\n\n\n"
            f"class {name}({kind.base_class}):\n"
            f"    pass\n")
        cmd = [sys.executable, "-m", "pythonfmu", "build", "-f", str(script),
               "-d", str(tmp / "out"), "--no-external-tool", "--handle-state",
               "--serialize-state"]
        if kind.documentation.is_dir():
            cmd += ["--doc", str(kind.documentation)]
        cmd += project_files
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join([str(tmp)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
        proc = subprocess.run(cmd, cwd=tmp, env=env, capture_output=True, text=True)
        built = tmp / "out" / f"{name}.fmu"
        if proc.returncode != 0 or not built.exists():
            raise BuildError(f"building {dest.name} failed:\n{proc.stdout}\n{proc.stderr}".strip())
        _repack(built, name, wrapper, python_env(), kind.directional_derivative)
        partial = dest.with_suffix(".fmu.partial")
        shutil.copy2(built, partial)
        os.replace(partial, dest)   # never leave a half-written FMU under the final name
    return dest


def build_rotor(outdir: str | os.PathLike = DEFAULT_OUTDIR) -> Path:
    """Build (or reuse) the rotor FMU ``<outdir>/rotor.fmu``."""
    return _build(ROTOR, Path(outdir) / "rotor.fmu", None)


def build_fuselage(airframe_toml: str | os.PathLike, outdir: str | os.PathLike = DEFAULT_OUTDIR) -> Path:
    """Build (or reuse) ``<outdir>/fuselage-<airframe stem>.fmu`` with the airframe embedded."""
    airframe = Path(airframe_toml).resolve()
    if not airframe.is_file():
        raise FileNotFoundError(f"{airframe_toml}: airframe file not found")
    return _build(FUSELAGE, Path(outdir) / f"fuselage-{airframe.stem}.fmu", airframe,
                  precheck=lambda: check_airframe(airframe_toml))


def check_airframe(airframe_toml) -> None:
    """Parse and assemble the airframe before building, so a bad file is a user error
    (the shared InputError: one line naming the file, the table/entry and the problem)
    instead of a pythonfmu failure with a traceback."""
    from helicosim_fuselage import FuselageModel, load_airframe
    FuselageModel(load_airframe(Path(airframe_toml)))
