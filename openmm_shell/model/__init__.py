"""The model: the network, its OpenMM forces and integrator, excitations, and the NumPy reference."""
