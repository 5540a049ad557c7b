"""The top layer: the commands (run, dataset, evaluate, experiments) and the Gymnasium env, over the
environments and the subpackages for the outputs of a run, the sweeps and a person in the loop."""
