"""Pure physics of the board's parts, one module per part (no external programs)."""
