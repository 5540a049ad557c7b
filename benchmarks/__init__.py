"""Measurements: one module a benchmark, each with a `run` that returns its figures (`python -m benchmarks
NAME [--json]`), and the documents' tables rendered from their JSON (`python -m benchmarks tables`)."""

# The benchmarks `python -m benchmarks` lists and runs, by module name (tests/test_benchmark_cli.py holds the
# tuple to the modules of this package that define `run`); the other modules are rules, renderers and helpers.
BENCHMARKS = (
    "answers",
    "belief",
    "close_range",
    "cnn",
    "decision_cnn",
    "driving",
    "env",
    "estimation",
    "fleming_reward",
    "fuzz",
    "guards",
    "guards_cost",
    "loop",
    "motion",
    "questions",
    "scaling",
    "search",
    "seconds_saved",
    "signal_sites",
    "soak",
    "starts",
    "tuning",
    "voi",
    "web",
    "web_flood",
    "world",
)
