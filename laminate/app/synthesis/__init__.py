"""``laminate synthesize``: from a task (targets to reach, hold and track, a sheet, a payload) to
design files, by an Optuna search whose trials run on Dask.

task (the task file) -> families (a design from sampled numbers) -> trial (the staged checks)
-> search (the study and the workers) -> outputs, pareto_plot, report (what DIR holds).
"""
