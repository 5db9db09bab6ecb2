"""Knowledge-aware planning: grid search, multi-robot space-time planning, motion."""
