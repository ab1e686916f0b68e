"""The adversarial corpus: hostile inputs for the command line (tests only)."""
