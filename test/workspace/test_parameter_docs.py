"""docs/NODES.md's parameter tables are the schemas the nodes declare from (no drift)."""

import dataclasses
from pathlib import Path

from rhothetaphi_bringup.parameter_docs import main, render, schemas
from rhothetaphi_ros.parameter_schema import ParameterDescription, markdown_table

NODES_MD = Path(__file__).resolve().parents[2] / "docs" / "NODES.md"


def test_the_tables_in_nodes_md_are_the_schemas(capsys):
    assert main(["--check", str(NODES_MD)]) == 0, capsys.readouterr().err


def test_every_parameter_of_both_nodes_has_a_row():
    text = NODES_MD.read_text()
    for node, descriptions in schemas().items():
        block = text.split(f"<!-- parameters: {node} -->")[1].split("<!-- /parameters:")[0]
        for d in descriptions:
            assert f"| `{d.name}` |" in block, (node, d.name)


def test_a_changed_schema_is_caught_and_regenerated(tmp_path, capsys):
    stale = tmp_path / "NODES.md"
    stale.write_text(NODES_MD.read_text())
    tables = schemas()
    first = tables["simulator"][0]
    tables["simulator"] = (dataclasses.replace(first, default="x.yaml"), *tables["simulator"][1:])
    stale.write_text(render(stale.read_text(), tables))  # the docs of another schema
    assert main(["--check", str(stale)]) == 1
    assert "differs from the parameter schemas" in capsys.readouterr().err
    assert main([str(stale)]) == 0  # regenerated
    assert stale.read_text() == NODES_MD.read_text()


def test_a_missing_marker_is_an_error(tmp_path, capsys):
    path = tmp_path / "NODES.md"
    path.write_text("no markers\n")
    assert main(["--check", str(path)]) == 2
    assert "parameters: simulator" in capsys.readouterr().err


def test_the_table_shows_type_default_range_and_escapes_pipes():
    table = markdown_table(
        [
            ParameterDescription("a", 0.5, "double", "x | y", minimum=0.0, maximum=1.0),
            ParameterDescription("b", (), "double_array", "z", read_only=True),
        ]
    )
    assert "| `a` | double | `0.5` | [0, 1] | yes | x \\| y |" in table
    assert "| `b` | double_array | `[]` |  | no | z |" in table
