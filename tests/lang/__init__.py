"""The language: loading, validation, the parser, units and derived params."""
