"""The air side: channel resistance and compliance from the laid-out laminate, and the pumps' sustained pressures."""
