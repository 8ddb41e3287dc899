"""``python -m laminate``: the command line, as the ``laminate`` console script runs it."""

from laminate.cli import app

if __name__ == "__main__":
    app(prog_name="laminate")
