"""The committed JSON Schema of the design file: current, and true to the validator."""

from __future__ import annotations

import copy
import json

import pytest
import yaml
from typer.testing import CliRunner

from conftest import DESIGNS, SHIPPED
from design_examples import chain_data
from laminate.app.cli import app
from laminate.app.cli.schema import schema_text

SCHEMA_FILE = DESIGNS / "schema.json"


def schema() -> dict:
    return json.loads(SCHEMA_FILE.read_text(encoding="utf-8"))


def shipped_data(name: str) -> dict:
    return yaml.safe_load((DESIGNS / f"{name}.yaml").read_text())


def test_committed_schema_is_current():
    assert SCHEMA_FILE.read_text(encoding="utf-8") == schema_text(), (
        "designs/schema.json is stale: run `laminate schema` and commit it"
    )


def test_schema_command_writes_the_schema(tmp_path):
    target = tmp_path / "sub" / "schema.json"
    result = CliRunner().invoke(app, ["schema", "-o", str(target)])
    assert result.exit_code == 0, result.output
    assert target.read_text(encoding="utf-8") == schema_text()


def test_schema_structure_covers_the_shipped_designs():
    """Without a validator: every key the shipped designs use is a property the schema declares,
    and every required top-level property is given."""
    document = schema()
    assert document["$schema"].endswith("2020-12/schema")
    properties = document["properties"]
    for name in SHIPPED:
        data = shipped_data(name)
        assert set(data) <= set(properties), name
        assert set(document.get("required", [])) <= set(data), name
    assert document.get("additionalProperties") is False


@pytest.fixture(scope="module")
def validator():
    jsonschema = pytest.importorskip("jsonschema")
    document = schema()
    jsonschema.Draft202012Validator.check_schema(document)
    return jsonschema.Draft202012Validator(document)


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_designs_validate_against_the_schema(name, validator):
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in validator.iter_errors(shipped_data(name))]
    assert not errors


def test_generated_and_outline_designs_validate(validator, outline_data):
    for data in (chain_data(3), outline_data("oblique"), outline_data("three")):
        errors = [f"{list(e.absolute_path)}: {e.message}" for e in validator.iter_errors(data)]
        assert not errors, data["name"]


@pytest.mark.parametrize(
    "change, where",
    [
        (lambda d: d["linkage"]["chain"]["base"].update(wdith_mm=3), ["linkage", "chain", "base"]),
        (lambda d: d["linkage"]["chain"]["links"][0]["joint"].update(gap_mm=-1),
         ["linkage", "chain", "links", 0, "joint", "gap_mm"]),
        (lambda d: d["linkage"]["chain"]["links"][0]["joint"].pop("pouch"), ["linkage", "chain", "links", 0, "joint"]),
        (lambda d: d.update(stack="popupcad"), ["stack"]),
    ],
    ids=["unknown key", "negative gap", "missing pouch", "unknown preset"],
)
def test_schema_rejects_what_the_validator_rejects(change, where, validator):
    data = copy.deepcopy(shipped_data("single_joint"))
    change(data)
    errors = list(validator.iter_errors(data))
    assert errors
    paths = [list(e.absolute_path) for e in all_errors(errors)]
    assert where in paths, paths


def all_errors(errors):
    """The errors and, through anyOf branches, the errors under them."""
    for error in errors:
        yield error
        yield from all_errors(error.context or [])
