"""The contract's documentation is generated from the contract (helicosim_fmi.contract)."""
from pathlib import Path

from helicosim_fmi import contract

from helicosim.contract import fuselage_table_markdown

REPO = Path(__file__).resolve().parents[2]


def test_fmi_interface_table_is_generated_from_the_contract():
    table = fuselage_table_markdown()
    assert table in (REPO / "docs" / "fmi-interface.md").read_text(), \
        "docs/fmi-interface.md: regenerate (python -m helicosim.contract --update docs/fmi-interface.md)"
    for name in contract.FUSELAGE_PARAMETERS:
        assert f"| `{name}` |" in table


def test_blade_quantities_are_documented():
    text = (REPO / "docs" / "fmi-interface.md").read_text()
    assert " ".join(contract.BLADE_QUANTITIES[:4]) in " ".join(text.split())
