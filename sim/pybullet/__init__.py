"""The pybullet digital twin: a physics backend for the executive (see docs/DESIGN.md, "The
pybullet twin"). DIRECT by default; every pybullet call names its client."""
