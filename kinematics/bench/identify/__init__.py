"""``laminate identify``: every model parameter from bench logs, each with a standard error and
its fit's residual (docs/model.md §8, "The bench")."""
