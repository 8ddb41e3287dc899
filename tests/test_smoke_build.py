"""The shipped designs build end to end from the command line."""

from pathlib import Path

from typer.testing import CliRunner

from laminate.cli import app

DESIGNS = Path(__file__).resolve().parents[1] / "designs"


def test_shipped_designs_build(tmp_path):
    runner = CliRunner()
    for design in ("single_joint", "manipulator_3dof"):
        out = tmp_path / design
        result = runner.invoke(app, ["build", str(DESIGNS / f"{design}.yaml"), "-o", str(out)])
        assert result.exit_code == 0, result.output
        assert (out / "manifest.json").is_file()
        assert (out / "cut" / "03_fr4.dxf").is_file()
