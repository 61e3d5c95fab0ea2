"""The drying leaf: a shrinking lamina on a non-shrinking midvein (the paper's model)."""
