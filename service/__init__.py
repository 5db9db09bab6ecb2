"""The composition root: settings, the CLI, later the HTTP service. Nothing imports it."""
