"""The pybullet digital twin (a later issue)."""
