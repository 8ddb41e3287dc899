"""Pictures drawn directly, without a plotting library's figure machinery.

A :class:`~drawing.canvas.Canvas` collects lines, circles, polygons, dots and text in pixel
coordinates, in named groups, and writes them as SVG text (each group a ``<g id=...>``) or paints
them to a PNG with Pillow (anti-aliased by drawing at twice the size and halving it). On top of
it, :mod:`drawing.axes` maps data to pixels and draws ticks, labels, grids, legends and colour
bars; :mod:`drawing.colours` holds the viridis map.

A leaf package: it knows nothing of laminates, robots or files beyond the picture (the import
contracts in ``pyproject.toml`` say so), so both ``export`` and ``kinematics`` draw with it.
Matplotlib's figure machinery costs ~0.2 s to import and ~0.1-0.3 s per figure; these pictures
take milliseconds (``bench/build.py``).
"""
