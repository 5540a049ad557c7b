"""Many episodes: the sweep runner (local workers or Ray), its results folder and the statistics."""
