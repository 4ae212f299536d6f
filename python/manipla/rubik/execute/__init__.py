"""Executing a Rubik plan: the cell in MuJoCo with a physical cube and fingered grippers, driven by
the agents (MP sequencing the skills, an ECP per arm, EDPs on the simulation)."""
