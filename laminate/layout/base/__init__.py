"""What every stage of the layout shares, below them all: the ring walks and bands of the wall,
local frames, and the sizes the design's numbers give a joint and a port before any geometry."""
