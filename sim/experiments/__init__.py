"""`python -m sim.experiments`: the paper's grid-world study, stage by stage."""
