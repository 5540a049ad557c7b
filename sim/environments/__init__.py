"""The environments: the search episode and the grid world, their scenarios, settings and task rules."""
