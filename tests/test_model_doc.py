"""``docs/model.md`` is in the repository, and every citation of it points there, at a section
it has: in the code, the docs, the designs, the tests and what the commands print."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

from conftest import REPO

MODEL = REPO / "docs/model.md"
SCANNED = ("laminate", "export", "kinematics", "designs", "docs", "tests", "bench")
SUFFIXES = {".py", ".md", ".yaml", ".yml", ".txt", ".toml"}
CITATION = re.compile(r"docs/model\.md(?P<tail>(?:\s*(?:§\d+|,|and|-|–))*)")


def sections() -> set[int]:
    return {int(n) for n in re.findall(r"^## (\d+)\. ", MODEL.read_text(encoding="utf-8"), re.M)}


def text_files() -> list[Path]:
    files = [REPO / "README.md", REPO / "Makefile"]
    for folder in SCANNED:
        files += [p for p in (REPO / folder).rglob("*") if p.suffix in SUFFIXES and p.is_file()]
    return files


def test_the_model_is_in_the_repository_with_its_sections():
    assert MODEL.is_file()
    assert sections() == set(range(1, 9)), "sections 1-7 of the reference and 8, how the code implements them"


def test_the_readme_links_it():
    assert "](docs/model.md)" in (REPO / "README.md").read_text(encoding="utf-8")


def test_every_citation_points_at_docs_model_md_and_a_section_it_has():
    known = sections()
    bad = []
    count = 0
    for path in text_files():
        text = path.read_text(encoding="utf-8")
        rel = path.relative_to(REPO)
        for match in re.finditer(r"model\.md", text):
            line = text.count("\n", 0, match.start()) + 1
            if text[max(match.start() - 5, 0):match.start()] != "docs/" and path != MODEL:
                bad.append(f"{rel}:{line}: cites the model without its place in the repository, docs/model.md")
        for match in CITATION.finditer(text):
            count += 1
            line = text.count("\n", 0, match.start()) + 1
            for number in re.findall(r"§(\d+)", match.group("tail")):
                if int(number) not in known:
                    bad.append(f"{rel}:{line}: docs/model.md §{number} does not exist")
        assert "shared/reference" not in text or path.name == Path(__file__).name, f"{rel} points outside the repository"
    assert count > 20, "the scan found the citations"
    assert not bad, "\n".join(bad)


def test_sections_cited_inside_the_model_exist():
    text = MODEL.read_text(encoding="utf-8")
    cited = {int(n) for n in re.findall(r"§(\d+)", text)}
    assert cited and cited <= sections()


def test_what_check_prints_cites_the_repository_copy():
    from typer.testing import CliRunner

    from laminate.app.cli import app

    for args in (["check", str(REPO / "designs" / "single_joint.yaml")],
                 ["check", "--verbose", str(REPO / "designs" / "single_joint.yaml")]):
        output = CliRunner().invoke(app, args).output
        assert "docs/model.md §6" in " ".join(output.split())


@pytest.mark.parametrize("module", sorted(set(re.findall(
    r"`((?:laminate|kinematics|export)(?:\.\w+)+)`",
    MODEL.read_text(encoding="utf-8").split("## 8. ", 1)[1]))))
def test_the_modules_the_model_names_exist(module):
    """A module, or a name in one (``laminate.joint_physics.units.PA_PER_PSI``)."""
    parts = module.split(".")
    obj = importlib.import_module(parts[0])
    for i, name in enumerate(parts[1:], start=2):
        if not hasattr(obj, name):
            try:
                importlib.import_module(".".join(parts[:i]))
            except ModuleNotFoundError:
                pytest.fail(f"docs/model.md §8 names {module}, which does not exist")
        obj = getattr(obj, name)
