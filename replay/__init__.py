"""Velocity replay (a later issue)."""
