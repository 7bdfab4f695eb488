"""The shell as an OpenMM ``Topology``: what ``Simulation``, PDB files and viewers see."""

from __future__ import annotations

import openmm.app as app

from openmm_shell.model.network import ShellNetwork

#: Atom names per vertex kind: C60 atoms, pentagon centres, hexagon centres, other meshes.
ATOM_NAMES = {"C60": "C", "PEN": "CP", "HEX": "CH", "V": "V"}

def shell_topology(network: ShellNetwork) -> app.Topology:
    """An OpenMM Topology of the shell: one residue per vertex, named by its kind (``C60``,
    ``PEN``, ``HEX``; ``V`` for other meshes), and one bond per spring."""
    topology = app.Topology()
    chain = topology.addChain("S")
    atoms = []
    carbon = app.Element.getBySymbol("C")
    for i, kind in enumerate(network.vertex_kinds):
        residue = topology.addResidue(str(kind)[:3], chain, id=str(i + 1))
        atoms.append(topology.addAtom(ATOM_NAMES.get(str(kind), "V"), carbon, residue))
    for a, b in network.springs:
        topology.addBond(atoms[a], atoms[b])
    return topology


