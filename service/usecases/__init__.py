"""The workflows behind the CLI and the HTTP API, as functions ``(store, request) -> response``
over the models of :mod:`service.schemas` (one workflow, two front ends)."""
