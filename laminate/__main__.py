"""``python -m laminate``: the command line, as the ``laminate`` console script runs it."""

from laminate.app.cli import main

if __name__ == "__main__":
    main()
