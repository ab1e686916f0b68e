"""Input and output: automaton exports, trajectory files and figures."""
