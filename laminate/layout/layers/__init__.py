"""Stage 5: every layer's paths (cuts, welds, pads, bridges, release, registration), kerf-compensated."""
