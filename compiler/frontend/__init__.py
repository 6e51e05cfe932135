"""The front end: reading, parsing and lowering a mission and its map to the GR(1) IR (docs/design.md)."""
