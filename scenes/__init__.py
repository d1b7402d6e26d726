"""Bundled qfree scenes (JSON data files, one per scene)."""
