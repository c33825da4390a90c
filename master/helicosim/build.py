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
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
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


class BuildError(RuntimeError):
    """pythonfmu failed; the message carries its output."""


@dataclass(frozen=True)
class _FmuKind:
    package_dir: Path      # the physics package folder (copied under a hashed name)
    package: str           # its import name in the source tree
    base_class: str        # slave base class in <package>.fmu_slave
    model_prefix: str      # FMU model name prefix
    documentation: Path    # folder copied to the FMU's documentation/


ROTOR = _FmuKind(ROTOR_DIR / "helicosim_rotor", "helicosim_rotor", "RotorSlave",
                 "HelicosimRotor", ROTOR_DIR / "documentation")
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


def model_identifier(fmu: Path) -> str | None:
    """The modelIdentifier of an FMU on disk, or None if it is not a readable FMU."""
    try:
        with zipfile.ZipFile(fmu) as z:
            root = ElementTree.fromstring(z.read("modelDescription.xml"))
    except (OSError, KeyError, zipfile.BadZipFile, ElementTree.ParseError):
        return None
    cs = root.find("CoSimulation")
    return None if cs is None else cs.get("modelIdentifier")


def _build(kind: _FmuKind, dest: Path, airframe: Path | None, precheck=None) -> Path:
    digest = content_hash(kind, airframe)
    name = f"{kind.model_prefix}_{digest}"
    if dest.exists() and model_identifier(dest) == name:
        return dest
    if precheck is not None:
        precheck()
    dest.parent.mkdir(parents=True, exist_ok=True)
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
            "import ctypes as _ctypes\n"
            "_ctypes.pythonapi.Py_IncRef(_ctypes.py_object(globals()))\n\n\n"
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
