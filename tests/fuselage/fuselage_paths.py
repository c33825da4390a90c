"""Paths of the fuselage tests; also makes the source tree importable when the project
is not installed (imported by conftest.py and by the test modules)."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
AIRFRAMES = ROOT / "fmus" / "fuselage" / "airframes"
for p in (ROOT / "fmus" / "fuselage", ROOT / "master"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))
