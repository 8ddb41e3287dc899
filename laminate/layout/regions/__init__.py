"""Stage 2: each joint's region (frames, free spans) and the places of its pouch and sensor pads."""
