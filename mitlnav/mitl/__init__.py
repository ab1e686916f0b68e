"""The spec language: syntax tree, parser, printer and rewriting passes."""
