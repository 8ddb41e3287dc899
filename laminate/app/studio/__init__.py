"""``laminate serve``: the studio, a local web page of one design that follows its file.

One warm process: the server (:mod:`laminate.app.studio.server`, starlette on uvicorn) keeps
its imports and the last good build in memory, watches the design file (watchfiles) and, on each
save, rebuilds what the page shows (:mod:`laminate.app.studio.snapshot`: the preview's layers and
design-rule markers, the joints, the torque curves, the 3-D scene and the workspace) and tells the
page over server-sent events. A design that fails keeps the last good view under a banner
(:mod:`laminate.app.studio.failure`). The page's 3-D pose (sliders, a played motion) is computed
in the page from each joint's frame (:mod:`laminate.app.studio.posing`); the simulate panel runs
the chain simulator (:mod:`laminate.app.studio.simulation`).

The server reads the design file and never writes it; it serves its own assets and the outputs
it made for this design, looked up by name in memory, never a path from the request.
"""
