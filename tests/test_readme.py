"""README stays true: its model-file reference is the schema's, its two commands are there."""

from __future__ import annotations

from conftest import ROOT

from symaero.commands.schema import BEGIN, END, reference_text


def test_readme_schema_block_is_current():
    doc = (ROOT / "README.md").read_text()
    block = doc.split(BEGIN)[1].split(END)[0].strip()
    assert block == reference_text(), "run: symaero schema --readme README.md"


def test_readme_has_the_two_commands():
    doc = (ROOT / "README.md").read_text()
    for marker in ("<!-- main-command -->", "<!-- test-command -->"):
        after = doc.split(marker)[1]
        assert after.lstrip().startswith("```bash")
    assert "symaero simulate models/generic_transport.toml --input wake-vortex" in doc.split("<!-- main-command -->")[1].split("```")[1]
