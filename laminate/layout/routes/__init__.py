"""Stage 4: the channels routed along their lanes from each pouch to its port, and the ports' shapes."""
