"""Stage 1: the flat linkage, from the chain or the outline: link pieces, joint chords and the bending gaps."""
