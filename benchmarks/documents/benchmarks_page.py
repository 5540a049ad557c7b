"""docs/benchmarks.md's blocks: each benchmark's figures from its JSON, and the reruns after the moves set
beside the runs they reproduce."""

from __future__ import annotations

from benchmarks.documents.blocks import prose, table


def world_cell(w: dict) -> str:
    render = " / ".join(f"{ms:.1f}" for ms in w["render_ms"].values())
    return (
        f"physics step {w['physics_step_ms']:.2f} ms, world step {w['world_step_ms']:.2f} ms, cop camera "
        "render "
        f"{render} ms at {' / '.join(w['render_ms'])}, MPC solve median {w['mpc_solve_ms_median']:.2f} ms "
        "and "
        f"p95 {w['mpc_solve_ms_p95']:.2f} ms, {w['goals_reached']} of {w['goals_total']} goals reached, "
        f"{w['collisions']} collisions"
    )


def estimation_cell(e: dict) -> str:
    d = e["detector"]
    return (
        f"predict {e['predict_ms']:.2f} ms ({e['transitions'] / 1e6:.1f} M transitions), update "
        f"{e['update_ms']:.2f} ms, camera likelihood {e['camera_likelihood_ms']:.2f} ms, detector recall "
        f"{d['recall']:.3f} and false-positive rate {d['false_positive_rate']:.3f} on {d['frames']:,} frames"
    )


def voi_cell(v: dict) -> str:
    return (
        f"exact VOI of 16 questions on a Fleming belief: T=1 {v['T1_ms']:.2f} ms, T=2 {v['T2_ms']:.0f} ms, "
        f"T=3 {v['T3_ms'] / 1000:.2f} s, T=3 peak {v['T3_peak_mb']:.0f} MB (tracemalloc; "
        f"{v['T3_rss_delta_mb']:.0f} MB resident growth)"
    )


def voi_testbed_cell(v: dict) -> str:
    return (
        f"the same decision with the testbed's {v['n_questions']} questions, CPU time on a busy machine: the "
        f"batched kernel T=1 {v['T1_cpu_ms']:.2f} ms, T=2 {v['T2_cpu_ms']:.0f} ms, T=3 "
        f"{v['T3_cpu_ms'] / 1000:.2f} s (pruned: {100 * v['T3_evaluated_fraction']:.0f} % of the sequences "
        f"evaluated); planning.voi.exact's T=1 {v['before_T1_cpu_ms']:.2f} ms, T=2 "
        f"{v['before_T2_cpu_ms']:.0f} "
        f"ms, T=3 about {v['before_T3_cpu_ms_estimated'] / 1000:.0f} s (estimated; [Exact VOI past 16 "
        "questions](voi_scaling.md))"
    )


def loop_cell(loop: dict) -> str:
    rate, wall = loop["steps_per_s"], loop["wall_s"]
    return (
        f"{loop['steps']} steps (going on after the capture): {loop['scheduler']} T=1 "
        f"{rate['without_video']:.1f} steps/s without video, {rate['with_video']:.1f} with video "
        f"({wall['with_video']:.1f} s, a {loop['video']['mb']:.1f} MB {loop['video']['codec']} video); "
        f"cnn T=3 {loop['cnn_depth3_steps_per_s']:.1f} steps/s without video"
    )


def env_cell(env: dict) -> str:
    fresh, repeat, rate = (
        env["resets_match_fresh_builds"],
        env["repeated_run_identical"],
        env["env_steps_per_s"],
    )
    same = "identical" if fresh["identical"] else "not identical"
    return (
        f"environment built in {env['build_ms'] / 1000:.1f} s (mostly the motion model), first reset "
        f"{env['first_reset_ms']:.1f} ms, later resets {env['reset_ms']:.1f} ms (median); "
        f"{fresh['episodes']} "
        f"episodes of {fresh['steps']} steps after resets of one environment {same} to as many freshly "
        f"built ones, and a {repeat['steps']}-step run repeated with one seed "
        f"{'identical' if repeat['identical'] else 'not identical'}; {rate['without_info_voi']:.1f} question "
        f"periods per second ({rate['without_info_voi'] * env['decision_steps_per_env_step']:.0f} decision "
        f"steps/s), {rate['with_info_voi']:.1f} with `info_voi`"
    )


def close_range_cell(c: dict) -> str:
    w, k, g = c["whole"], c["clipped"], c["guessed"]
    low, high = g["true_range_m"]
    return (
        f"the detector's range and bearing errors at 0.2-1.0 m (the cop following the robber) on "
        f"{c['placements']} seeded rendered placements: 95th percentiles {w['bearing_deg_p95']:.2f} deg and "
        f"{w['range_m_p95']:.3f} m for a whole robber ({w['detections']} detections), "
        f"{k['bearing_deg_p95']:.2f} deg and {k['range_m_p95']:.3f} m when the image side cuts it "
        f"({k['detections']}), {g['bearing_deg_p95']:.1f} deg and {g['range_m_p95']:.2f} m when the range is "
        f"guessed ({g['detections']}; true ranges {low:.2f}-{high:.2f} m)"
    )


def soak_cell(s: dict) -> str:
    mpc, kinds = s["mpc_fallbacks"], s["collisions_by_kind"]
    return (
        f"`--steps N` (default 10,000): one episode of N decision steps going on after the capture, seed 0. "
        f"Measured at {s['steps']:,} steps with {s['scheduler']}, T={s['horizon']} (the default then): "
        f"`nan_count` {s['nan_count']}, resident memory {s['rss_mb_at_1000']:.1f} MB at step 1,000 and "
        f"{s['rss_mb_at_10000']:.1f} MB at {s['steps']:,} (+{s['rss_growth_mb']:.1f} MB), "
        f"{s['steps_per_s_first_1000']:.1f} steps/s over the first 1,000 and "
        f"{s['steps_per_s_last_1000']:.1f} "
        f"over the last 1,000; MPC fallbacks: {mpc['ipopt']} IPOPT solves, {mpc['previous_plan']} to the "
        f"previous plan, {mpc['stop']} to a stop; {s['collisions']} collisions (obstacle "
        f"{kinds['obstacle']}, "
        f"robber {kinds['robber']}); {s['wall_s']:.0f} s on a shared machine; the cop held back a forward "
        f"command near the robber in {s['forward_commands_held_back']:,} control periods"
    )


def web_cell(w: dict) -> str:
    return (
        f"a person's page in headless Chromium (answering {w['answers']} questions of a {w['steps']}-step "
        "run, "
        f"seed {w['seed']}): click to the next overhead frame median {w['click_to_frame_ms_median']:.0f} ms, "
        f"p95 {w['click_to_frame_ms_p95']:.0f} ms (target {w['latency_target_ms']:.0f} ms); mean step "
        f"{w['mean_step_s']:.3f} s against {w['target_step_s']:g} s; its screenshot "
        f"`{w['screenshot']}` (`--figure`) "
        "([Play the guard](person.md))"
    )


def fuzz_cell(f: dict, first: dict, opening: dict, runner: dict) -> str:
    by = ", ".join(f"{n} `{c}`" for c, n in sorted(f["by_command"].items(), key=lambda kv: -kv[1]))
    found = ", ".join(str(x["seed"]) for x in first["findings"])
    exits = ", ".join(f"{code} in {n}" for code, n in f["by_exit"].items())
    if "signals" not in f:  # the fuzzer before its signal cases
        said = "an exit status other than 0, 1, 2 or 130"
        signals = ""
    else:
        said = "an exit status other than 0, 1, 2 or 128 + the signal it was sent"
        signals = (
            f"; {f['signals']} cases sent a stop signal: {f['signal_faults']} signals ignored or processes "
            f"left, {f['lost_outputs']} outputs lost"
        )
    commit = f", on commit `{f['commit'][:10]}`" if f.get("commit") else ""
    crashed = [x["seed"] for x in opening["findings"] if x["first_line"].startswith("Traceback")]
    builds = opening["not_one_line"] - opening["tracebacks"]  # all stopped sim.opening builds in that pass
    return (
        "`--seeds N` cases from `--first-seed`: random option values (good and bad), random bit flips "
        "of a scene file, a checkpoint and a dataset, and stop signals, fed to each command; a case fails "
        "on a "
        f"traceback, {said}, a failure not in one line, or a file changed "
        f"that it was not asked to write. `docs/benchmarks/fuzz.json`: {f['cases']} cases (seeds "
        f"{f['seeds'][0]}-{f['seeds'][1]}{commit}), exit status {exits}: "
        f"{f['tracebacks']} tracebacks, {f['changed_files']} changed files, {f['not_one_line']} failed cases "
        f"not in one line{signals} ({by}). The pass before the first fixes "
        f"(`docs/benchmarks/fuzz_first_pass.json`) had {first['tracebacks']} traceback (seed {found}), now "
        "a test; the first pass that fed `sim.opening` too (`docs/benchmarks/fuzz_opening_first_pass.json`, "
        f"commit `{opening['commit'][:10]}`) had {opening['tracebacks']} tracebacks (seeds "
        f"{', '.join(map(str, crashed))}: a dataset whose compressed stream zlib refuses) and "
        f"{builds} stopped builds whose progress lines made more than one line, now tests; the first "
        f"pass on commit `{runner['commit'][:10]}` (`docs/benchmarks/fuzz_runner_first_pass.json`) had "
        f"{runner['tracebacks']} traceback (seed {', '.join(str(x['seed']) for x in runner['findings'])}: "
        "a Ctrl-C to the whole group as a sweep's worker started, which multiprocessing's resource "
        "tracker had let through), now a test"
    )


def signal_sites_cell(s: dict, before: dict) -> str:
    rows = ", ".join(f"`{row}` {figures['sites']}" for row, figures in s["rows"].items())
    commit = f", on commit `{s['commit'][:10]}`" if s.get("commit") else ""
    return (
        "a SIGTERM sent from inside, at the first call and return of every distinct function (Python's "
        f"and C's) that {s['periods']} question periods of a search episode run (seed {s['seed']}), one "
        "site a trial, under the commands' stop handling; a trial fails on an exception other than the "
        "stop's, a stop lost, or a hang. `docs/benchmarks/signal_sites.json`: "
        f"{s['sites']} sites ({rows}){commit}, "
        f"{sum(f['seconds'] for f in s['rows'].values()):.0f} s: {s['faults']} faults, "
        f"{s['ran_on']} stops lost, "
        f"{s['hung']} hangs. On commit `{before['commit'][:10]}`, before the fixes it was built after "
        f"(`docs/benchmarks/signal_sites_before_fixes.json`, row `default`): {before['faults']} faults "
        f"and {before['hung']} hangs of {before['sites']} sites, a stop mid-frame that ctypes gave back "
        "as its own ArgumentError (seen in CI) and a stop inside the belief predictor's hand-over that "
        "left the executor's lock held; both are tests now (tests/test_faults.py)"
    )


NAMES = (
    "world",
    "estimation",
    "voi_after",
    "voi_testbed",
    "loop",
    "env",
    "close_range",
    "soak",
    "web",
    "fuzz",
    "signal_sites",
)
BENCHMARK_SOURCES = tuple(
    f"docs/benchmarks/{name}.json"
    for name in (
        *NAMES,
        "fuzz_first_pass",
        "signal_sites_before_fixes",
        "fuzz_opening_first_pass",
        "fuzz_runner_first_pass",
    )
)
LINKED = (  # benchmarks whose figures live on another page: (name, what it measures, where)
    ("scaling", "exact and CNN decision time for 16, 32 and 68 questions", "[Exact VOI](voi_scaling.md)"),
    (
        "questions",
        "the softmax models of both question sets, and their images",
        "[Estimation](estimation.md)",
    ),
    (
        "belief",
        "the belief's calibration: coverage of its 50 % and 90 % regions",
        "[Estimation](estimation.md)",
    ),
    (
        "motion",
        "the robber's measured displacements against the motion model's",
        "[Estimation](estimation.md)",
    ),
    ("search", "every scheduler's capture steps on the same seeds", "[The search](search.md)"),
    ("tuning", "the candidate rows on the tuning seeds and the default's rule", "[The search](search.md)"),
    ("web_flood", "a person's page flooded with statements", "[Play the guard](person.md)"),
    ("cnn", "every network formulation on one dataset, and the data size", "[Results](RESULTS.md)"),
    ("fleming_reward", "the paper's reward learning like for like", "[Results](RESULTS.md)"),
    ("decision_cnn", "the network of the decision VOI", "[The search](search.md)"),
    ("guards", "every guard profile, the learning on and off", "[Guards](guards.md)"),
    ("guards_cost", "a question cost with four guards", "[Guards](guards.md)"),
    ("driving", "the cop's driving variants on the tuning seeds", "[Questions worth asking](questions.md)"),
    (
        "seconds_saved",
        "predicted against actual seconds saved by a question",
        "[Questions worth asking](questions.md)",
    ),
    ("answers", "what each answer does to the belief, by row", "[Questions worth asking](questions.md)"),
    ("starts", "where the robber starts on each seed, by room", "[Questions worth asking](questions.md)"),
)


def benchmarks_table(*figures: dict) -> str:
    """The benchmarks and their figures, one row each (the JSON of `BENCHMARK_SOURCES`, in order)."""
    world, est, voi, testbed, loop, env, close, soak, web, fuzz, sites, *passes = figures
    first, sites_before, opening, runner = passes
    cells = [
        world_cell(world), estimation_cell(est), voi_cell(voi), voi_testbed_cell(testbed), loop_cell(loop),
        env_cell(env), close_range_cell(close), soak_cell(soak), web_cell(web),
        fuzz_cell(fuzz, first, opening, runner), signal_sites_cell(sites, sites_before),
    ]  # fmt: skip
    names = [
        "world",
        "estimation",
        "voi",
        "voi --questions testbed",
        "loop",
        "env",
        "close_range",
        "soak",
        "web",
    ]
    rows = [
        [f"`{name}`", cell, f"`{source.rsplit('/', 1)[1]}`"]
        for name, cell, source in zip([*names, *NAMES[-2:]], cells, BENCHMARK_SOURCES, strict=False)
    ]
    rows += [[f"`{name}`", f"{what}: {where}", ""] for name, what, where in LINKED]
    return table(["benchmark", "figures", "JSON (`docs/benchmarks/`)"], rows)


def _episode_key(episode: dict) -> tuple[str, int]:
    return episode["scheduler"], episode["seed"]


def search_rerun(rerun: dict, table_run: dict, plan_run: dict) -> str:
    """The search benchmark rerun after the moves, set episode by episode beside the table's run (and the
    planner's episodes, kept apart since the planner left the table)."""
    before = {_episode_key(e): e for e in table_run["episodes"] + plan_run["episodes"]}
    shared = [e for e in rerun["episodes"] if _episode_key(e) in before]
    same = [e for e in shared if (e["capture_step"], e["questions"]) == _outcome(before[_episode_key(e)])]
    differ = sorted({e["scheduler"] for e in shared if e not in same})
    rows = sorted({e["scheduler"] for e in shared})
    return prose(
        "`python -m benchmarks search --json --seeds 20` on the code after `planning/` moved into folders "
        f"(`docs/benchmarks/search_after_moves_seeds0-19.json`, {len(rows)} rows): of its {len(shared)} "
        "episodes "
        "that `docs/benchmarks/search.json` or `docs/benchmarks/search_plan.json` also holds, "
        f"{len(same)} have the same capture step and the same "
        "number of questions"
        + (f"; the rows that differ: {', '.join(f'`{r}`' for r in differ)}." if differ else ".")
    )


def _outcome(episode: dict) -> tuple[int, int]:
    return episode["capture_step"], episode["questions"]


def belief_rerun(rerun: dict, before: dict) -> str:
    """The belief benchmark rerun after the moves against the run before them."""
    keys = sorted(set(rerun) & set(before))
    differ = [k for k in keys if rerun[k] != before[k]]
    only = sorted(set(rerun) ^ set(before))
    return prose(
        f"`python -m benchmarks belief --json --episodes {rerun['episodes']}` after the moves "
        "(`docs/benchmarks/belief_after_moves.json`) against the run before them "
        f"(`docs/benchmarks/belief_keep_clear_turn.json`): {len(keys) - len(differ)} of the {len(keys)} "
        "keys both hold have the same figures"
        + (f" (differ: {', '.join(f'`{k}`' for k in differ)})" if differ else "")
        + (f"; only one of them holds {', '.join(f'`{k}`' for k in only)}." if only else ".")
    )
