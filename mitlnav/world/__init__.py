"""Worlds: value types, the YAML loader and sphere-world geometry."""
