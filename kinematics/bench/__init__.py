"""The bench: the design's laminate on an Arduino running StandardFirmata (or the emulator that
speaks for one), identification experiments and fits (docs/model.md §8, "The bench")."""
