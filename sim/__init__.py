"""The top layer: the search episode as an environment, its Gymnasium wrapper, and the commands."""
