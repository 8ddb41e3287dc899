"""What-ifs above the layout: how much wider a design must be, found by re-running the stages on a widened copy."""
