"""Paths of the fuselage tests (imported by conftest.py and by the test modules; pytest
puts this folder on sys.path; the packages come from the environment)."""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
AIRFRAMES = ROOT / "fmus" / "fuselage" / "airframes"
