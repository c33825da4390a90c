"""The installable package lists every Python package in the tree (a missing entry in
pyproject.toml would only show up on a non-editable install)."""
import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_every_package_is_listed_in_pyproject():
    cfg = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(cfg["packages"])
    found = set()
    for top, folder in cfg["package-dir"].items():
        root = REPO / folder
        for init in root.rglob("__init__.py"):
            if "__pycache__" in init.parts:
                continue
            rel = init.parent.relative_to(root)
            found.add(".".join((top,) + rel.parts))
    assert found == listed, {"missing from pyproject": sorted(found - listed),
                             "listed but absent": sorted(listed - found)}
