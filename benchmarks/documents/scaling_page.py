"""docs/voi_scaling.md's blocks: exact VOI's cost against the number of questions, the batched kernel at
68 questions, whether the 68 catch sooner, and the 68-question networks in the closed loop."""

from __future__ import annotations

from benchmarks.documents.blocks import image, prose, table, verdict
from benchmarks.documents.search_page import mean, pairing

PAGE = "docs/voi_scaling.md"
DEPTHS = (1, 2, 3)


def scaling_intro(scaling: dict, quiet: dict) -> str:
    return prose(
        f"One Fleming decision (the scene's mixture prior predicted one question period), n = "
        f"{', '.join(str(n) for n in scaling['sizes'][:-1])} and {scaling['sizes'][-1]} questions (32: "
        f"{scaling['subset_32']}). Times are CPU milliseconds of the process (single-threaded kernels), "
        "taken on the shared 2-core machine under load, where even CPU time runs well above a quiet "
        f"machine's (planning.voi.exact's 16-question T=2 took {quiet['T2_ms']:.0f} ms in the `voi` "
        "benchmark's "
        f"quiet run, {scaling['reference_ms:n16_T2']:.0f} ms here): compare the rows with each other, not "
        "with the quiet figures elsewhere."
    )


def scaling_table(s: dict) -> str:
    head = ["n", "batched T=1", "T=2", "T=3 (sequences evaluated)", "planning.voi.exact T=1", "T=2", "T=3",
            "CNN reward", "CNN policy"]  # fmt: skip
    rows = [
        [
            str(n),
            f"{s[f'exact_ms:n{n}_T1']:g}",
            f"{s[f'exact_ms:n{n}_T2']:g}",
            f"{s[f'exact_ms:n{n}_T3']:g} ({s[f'exact_evaluated_fraction:n{n}_T3']:g})",
            *(f"{s[f'reference_ms:n{n}_T{t}']:g}" for t in DEPTHS),
            f"{s[f'cnn_reward_ms:n{n}']:g}",
            f"{s[f'cnn_policy_ms:n{n}']:g}",
        ]
        for n in s["sizes"]
    ]
    return table(head, rows)


def scaling_notes(s: dict) -> str:
    n = s["sizes"][-1]
    peaks = ", ".join(f"{s[f'exact_peak_rss_delta_mb:n{k}_T3']:g}" for k in s["sizes"])
    faster = s[f"reference_ms:n{n}_T3"] / s[f"exact_ms:n{n}_T3"]
    sequences = n**3
    return prose(
        f"- Every cell was measured within the {s['limit_s']:g} s limit (none estimated).",
        f"- Peak resident growth of a depth-3 decision: {peaks} MB at n = {', '.join(map(str, s['sizes']))}.",
        "- At T=2 the work is one prediction per first-level node (n + 1 of them) and grows as n, not n^2: "
        f"planning.voi.exact's kernel takes {s[f'reference_ms:n{n}_T2']:g} ms at {n}, and the batched one's "
        f"gain there is small; at T=3 it is {faster:.1f} times faster at {n} (pruning evaluates "
        f"{100 * s[f'exact_evaluated_fraction:n{n}_T3']:.0f} % of the {sequences:,} sequences).",
        f"- **Break-even** (`break_even_n`). At T=1: {_break_even(s, 1)}; at T=2: {_break_even(s, 2)}; at "
        "T=3: "
        f"{_break_even(s, 3)}. At {n} questions the policy network is {s['speedup_at_68:policy_T2']:g} times "
        f"faster than exact at T=2 and {s['speedup_at_68:policy_T3']:g} times at T=3; the reward network, "
        f"whose cost grows with n (one action map per question), {s['speedup_at_68:reward_T2']:g} and "
        f"{s['speedup_at_68:reward_T3']:g} times.",
        "- The CNN times are of untrained networks (seeded weights: time does not depend on them): the "
        "reward formulation with each question's likelihood map as its action map (the `sensor` map; the "
        "paper's node strip fits 22 questions at most in 136 columns), and the policy formulation. The "
        "68-question networks trained since are below.",
    )


def _break_even(s: dict, depth: int) -> str:
    """Where each network becomes faster than exact VOI at one depth, as the benchmark states it."""
    return ", ".join(
        f"the {kind} network {s[f'break_even_n:{kind}_T{depth}']}" for kind in ("policy", "reward")
    )


def scaling_figure(s: dict) -> str:
    return image(s["figure"], PAGE, "Decision time against the number of questions")


def voi_testbed(v: dict, s: dict) -> str:
    """The voi benchmark at 68 questions, both kernels (voi_testbed.json)."""
    same = v["T1_same_best_as_before"] and v["T2_same_best_as_before"]
    return prose(
        "The voi benchmark at 68 questions, the contract's figures (CPU ms of the process; the wall time, "
        f"`T1_ms` etc., on the busy machine beside it): batched `T1_cpu_ms` {v['T1_cpu_ms']:g}, `T2_cpu_ms` "
        f"{v['T2_cpu_ms']:g}, `T3_cpu_ms` {v['T3_cpu_ms']:g} (wall {v['T1_ms']:g}, {v['T2_ms']:g} and "
        f"{v['T3_ms']:g} ms); planning.voi.exact's kernel, before: {v['before_T1_cpu_ms']:g} and "
        f"{v['before_T2_cpu_ms']:g} ms at T=1 and 2, and T=3 {v['before_T3_cpu_ms_estimated']:g} ms "
        "estimated "
        "from a sample (`before_T3_cpu_ms_estimated`; the scaling benchmark measured it at "
        f"{s['reference_ms:n68_T3']:g}). Targets of the issue: T=1 <= 5 ms "
        f"({verdict(v['T1_cpu_ms'] <= 5)}) and T=2 <= 1 s ({verdict(v['T2_cpu_ms'] <= 1000)}) in CPU time; "
        "T=3 "
        f"is measured. Both kernels choose {'the same' if same else 'different'} questions at T=1 and T=2 "
        f"(largest difference of a first question's VOI {v['T2_max_abs_diff_from_before']:.1e} nats, "
        "float32); "
        f"the best sequence at T=3 is worth {v['T3_best_voi']:g} nats.",
        f"- Prediction of one level at 68 questions (69 beliefs, 5 steps of the {v['transition_nnz']:,}-"
        f"transition walk): scipy's float32 sparse product {v['predict_69_scipy_cpu_ms']:g} ms, torch's CSR "
        f"kernel (int32 indices) {v['predict_69_torch_cpu_ms']:g} ms, in CPU time: torch pays a little, and "
        "it "
        "is what runs on a GPU. A precomputed operator does not pay: two steps of the walk already hold "
        f"{v['transition_squared_nnz']:,} transitions "
        f"({v['transition_squared_nnz'] / v['transition_nnz']:.1f} "
        "times one step's), so one two-step product costs more than two one-step ones.",
    )


def voi_paper(v: dict, quiet: dict) -> str:
    same = all(v[f"batched_T{t}_same_best"] for t in DEPTHS)
    diffs = ", ".join(f"{v[f'batched_T{t}_max_abs_diff']:.1e}" for t in DEPTHS)
    return prose(
        "The same 16-question decision as the `voi` row of [benchmarks](benchmarks.md), rerun on the busy "
        f"machine (wall time): both kernels choose {'the same' if same else 'a different'} best sequence at "
        f"every depth (`batched_T*_same_best`), with first-question VOI within {diffs} nats at T = 1, 2, 3 "
        f"(float32 inner levels in both); pruning evaluates {100 * v['batched_T3_evaluated_fraction']:.0f} % "
        "of the 4,096 depth-3 sequences. Its wall times (planning.voi.exact T=2 "
        f"{v['T2_ms']:g} ms against the quiet run's {quiet['T2_ms']:.0f}) are the load's, not the kernels'; "
        "the CPU times of the scaling table above are the comparison to read."
    )


def questions68(q: dict) -> str:
    """Does the bigger set catch sooner? (search_questions68.json: the rows' names then.)"""
    p = q["paired"]["default vs default 68"]
    low, high = p["mean_difference_ci95"]
    ms = {k: q["schedulers"][k]["decision_ms"]["median"] for k in ("default", "default 68")}
    captured = all(q["schedulers"][k]["capture_rate"] == 1.0 for k in ms)
    return prose(
        "`docs/benchmarks/search_questions68.json`: the default scheduler (decision, T=1) asking the "
        "paper's "
        "16 questions or the testbed's 68, on the same seeds "
        f"{q['first_seed']}-{q['first_seed'] + q['seeds'] - 1} "
        f"(the same robber start and route), at most {q['steps']} steps. "
        + ("Every episode of both rows ended in a capture: " if captured else "")
        + f"mean capture step {mean(q, 'default')} with the 16 and {mean(q, 'default 68')} with the 68; "
        "paired "
        f"over the seeds, the 16 took {p['mean_difference']:.2f} steps longer (95 % bootstrap interval "
        f"{low:.2f} to {high:.2f}), the 68 were sooner on {p['losses']} seeds, later on {p['wins']}, the "
        "same on "
        f"{p['ties']} (sign test p = {p['sign_test_p']:.3f}). The 68 cost more time a decision: a median "
        f"{ms['default 68']:.0f} ms against {ms['default']:.0f} ms (wall time on the busy machine; the "
        "decision "
        "VOI scores every question). The 68 win, so they are now the scene's default question set "
        '(`questions="testbed"` in the Fleming scenario): a run that names no `--questions` asks the 68, '
        "except a network scheduler, which asks the set its checkpoint was trained on."
    )


def evaluate68(*runs: dict) -> str:
    head = ["", "unique decisions", "top-1", "within 1 %", "regret", "normalised regret", "constant",
            "most-mass", "uncertain (normalised regret)"]  # fmt: skip
    rows = [
        [f"depth {r['horizon']}", str(r["unique_decisions"]), f"{r['top1_agreement']:.3f}",
         f"{r['within_1pct']:.3f}", f"{r['regret']:.3f}", f"{r['normalised_regret']:.3f}",
         *(f"{r['baselines'][b]['normalised_regret']:.3f}" for b in ("constant", "most-mass", "uncertain"))]
        for r in runs
    ]  # fmt: skip
    return table(head, rows)


def finetune(f: dict, tuned: dict, shipped: dict) -> str:
    """More of the search, tried: four networks on 900 early-search episodes, one chosen on validation."""
    runs = {r["run"]: r for r in f["runs"]}
    scratch, chosen = runs["scratch, 900 episodes"], runs[f["chosen_on_validation"]]
    kept = tuned["top1_agreement"] < shipped["top1_agreement"]
    return prose(
        "**More of the search, tried (not shipped).** The closed loop scores only the search (each episode "
        "ends at the capture), while most of the shipped network's training beliefs follow the capture. "
        f"New episodes of 40 steps ({f['beliefs']['900 episodes']:,} beliefs from 900 episodes) trained "
        f"{len(f['runs'])} networks, one chosen on validation "
        "(`docs/benchmarks/fleming68_search_finetune.json`, "
        f"a one-off script over the trainer; {chosen['validation']['beliefs']} distinct validation beliefs, "
        f"{chosen['test']['beliefs']} test): trained afresh, validation top-1 "
        f"{scratch['validation']['new']:.3f} "
        f"against the shipped network's {scratch['validation']['shipped']:.3f} on the same beliefs; "
        "fine-tuned "
        f"from the shipped weights (learning rate {chosen['settings']['learning_rate']:g}), "
        f"{chosen['validation']['new']:.3f}, chosen (test {chosen['test']['new']:.3f} against "
        f"{chosen['test']['shipped']:.3f}). In the closed loop on seeds "
        f"{tuned['seeds'][0]}-{tuned['seeds'][1]} "
        f"(`docs/benchmarks/evaluate68_depth1_finetuned.json`) it picks the best question on "
        f"{tuned['top1_agreement']:.3f} of {tuned['unique_decisions']} distinct beliefs against the shipped "
        f"network's {shipped['top1_agreement']:.3f} of {shipped['unique_decisions']}, with a normalised "
        "regret of "
        f"{tuned['normalised_regret']:.3f} against {shipped['normalised_regret']:.3f} and a mean capture of "
        f"{tuned['mean_capture_step']:.1f} steps against {shipped['mean_capture_step']:.1f}. "
        + ("Its top-1 is lower, so the shipped network stays." if kept else "Its top-1 is higher.")
    )


def targets68(d1: dict, d2: dict, s: dict) -> str:
    within, regret = d2["within_1pct"], d2["regret"]
    cnn = max(d1["cnn_ms"], d2["cnn_ms"])
    return prose(
        "**Targets (issue 18).** Depth 2 within 1 % of exact at >= 0.85 of the closed-loop decisions and "
        f"regret <= 0.02: **{verdict(within >= 0.85 and regret <= 0.02)}** ({within:.3f} and {regret:.3f}). "
        f"CNN <= 5 ms a decision: {verdict(cnn <= 5)} ({d1['cnn_ms']:.1f} and {d2['cnn_ms']:.1f} ms at "
        "depths 1 "
        "and 2, medians inside the evaluation on the busy machine). >= 100 times faster than exact at T=2: "
        f"**{verdict(d2['speedup'] >= 100)}** ({d2['speedup']:g} times: exact {d2['exact_ms']:.0f} ms on the "
        f"same run; the scaling table's untrained policy network gave {s['speedup_at_68:policy_T2']:g} on "
        "CPU "
        "time). "
        + ("Both beat" if _beats_baselines(d1) and _beats_baselines(d2) else "Not both beat")
        + " every cheap baseline's normalised regret on the same decisions (the table above)."
    )


def _beats_baselines(run: dict) -> bool:
    return all(b["normalised_regret"] > run["normalised_regret"] for b in run["baselines"].values())


def networks68_loop(search: dict) -> str:
    rows = ("cnn T=1 68", "cnn T=2 68", "exact 68", "exact", "decision 68")
    same = search["paired"]["exact vs exact 68"]["ties"]
    return prose(
        f"**In the closed loop** (the search table, seeds 0-{search['seeds'] - 1}, "
        "`docs/benchmarks/search_networks68.json` merged into `docs/benchmarks/search.json`): "
        + ", ".join(f"`{r}` {mean(search, r)} steps" for r in rows)
        + f"; `exact 68` and `exact` reach the same capture step on {same} of the {search['seeds']} seeds "
        "(the "
        'entropy VOI keeps choosing questions the two sets share, the rooms\' "inside" ones above all). '
        f"`cnn T=1 68` against `exact 68`: {pairing(search, 'cnn T=1 68', 'exact 68')}. Only the decision "
        "VOI "
        "turns the new relations into sooner captures."
    )


def reward68(r: dict) -> str:
    constant = r["baselines"]["constant"]["top1_agreement"]
    return prose(
        "In the same closed loop (`docs/benchmarks/evaluate68_depth1_reward.json`, `--model` that file) it "
        f"picks the best question at {r['top1_agreement']:.3f} of the {r['unique_decisions']} unique "
        "decisions, "
        f"**{'no better than' if r['top1_agreement'] <= constant else 'better than'} the constant question "
        f"({constant:.3f})**, in {r['cnn_ms']:.1f} ms a decision (the 68 action maps). It is not shipped. "
        "This "
        "is a budget-limited attempt, not the fair chance issue 19 asks of reward learning: its loss, class "
        "edges and capacity were not tuned, and it saw a quarter of the data."
    )
