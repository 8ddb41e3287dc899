"""The layout, its stages in order, each a pure function of the previous stage's frozen result:

1. :mod:`~laminate.layout.linkage` - the flat linkage: link pieces, joint chords and bending gaps;
2. :mod:`~laminate.layout.regions` - each joint's region and the places of its pouch and sensors;
3. :mod:`~laminate.layout.lanes` - the ports on the free edges and the lanes the channels take;
4. :mod:`~laminate.layout.routes` - the channels routed along the lanes, the port shapes;
5. :mod:`~laminate.layout.layers` - every layer's paths: cuts, welds, bridges, release, registration, kerf.

:mod:`~laminate.layout.build` runs them in order (``build_laminate``); :mod:`~laminate.layout.coupon`
lays out a test coupon through the same stages. :mod:`~laminate.layout.base.walls` holds the ring walks
and bands every stage uses. The import contract of ``pyproject.toml`` keeps the order.
"""
