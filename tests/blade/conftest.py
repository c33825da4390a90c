"""Put the rotor package (fmus/rotor) on sys.path for the blade tests."""
import sys
from pathlib import Path

_ROTOR = Path(__file__).resolve().parents[2] / "fmus" / "rotor"
if str(_ROTOR) not in sys.path:
    sys.path.insert(0, str(_ROTOR))
