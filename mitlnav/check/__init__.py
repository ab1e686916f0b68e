"""Checking: exact dense-time signals, the MITL monitor, atoms and the verdict."""
