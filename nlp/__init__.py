"""Rationale text to grounded facts with provenance."""
