"""Engines: each owns one OpenMM Context holding R >= 1 shells of one network with a scene's physics."""
