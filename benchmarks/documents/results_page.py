"""docs/RESULTS.md's Fleming paragraphs (the deep VOI estimator's study, its closed loop, the paper's
comparison like for like) and docs/learned.md's summary of them, each from the run it names."""

from __future__ import annotations

from benchmarks.documents.blocks import image, prose, table, verdict
from benchmarks.tables import PAPER_REWARD_RUN

PAGE = "docs/RESULTS.md"
PAPER_TOP1 = 0.9133  # the paper's depth-1 agreement on Fleming
DEPTH1_TOP1, ABOVE_BASELINE = 0.92, 0.15  # issue 19's depth-1 targets


def _run(cnn: dict, depth: int, name: str, fraction: float = 1.0) -> dict:
    return next(r for r in cnn["runs"] if (r["depth"], r["run"], r["fraction"]) == (depth, name, fraction))


def study_split(cnn: dict) -> str:
    """How the formulation study split its data (cnn.json)."""
    r = _run(cnn, 3, cnn["best_on_validation"]["3"])
    return prose(
        "`python -m benchmarks cnn --data fleming_d3.npz --json --figure docs/datasize.png` "
        "(`docs/benchmarks/cnn.json`): every run on "
        "the "
        "depth-3 file, split by episode (seeded) into training, validation and test episodes "
        f"({r['train_beliefs']:,} "
        f"training and {r['test_beliefs']} test beliefs; test seeds "
        f"{', '.join(map(str, r['test_seeds']))}). Early "
        "stopping on the validation regret; the run of each depth with the lowest validation regret is "
        f'chosen. Agreement and regret are over the {r["test_beliefs"]} test beliefs; "within 1 %" counts '
        "picks whose "
        "exact VOI is at least 0.99 of the best. The time is the median of one decision (all 16 questions, "
        "one "
        "batched call, one thread) over test beliefs."
    )


def study_notes(cnn: dict) -> str:
    """What the formulation table shows, with the figures it rests on."""
    log1, max1 = _run(cnn, 1, "policy adam log")["test"], _run(cnn, 1, "policy adam")["test"]
    best3 = _run(cnn, 3, cnn["best_on_validation"]["3"])["test"]
    return prose(
        "- **Policy learning wins**, as the paper found: the belief alone to the best of 16 questions. The "
        "per-question formulations (the paper's reward learning with 62 classes, and its regression head) "
        "learn the level of VOI across beliefs but not the small differences between the questions of one "
        "belief that decide the choice; predicting all 16 VOIs at once (`vector`) is better but still "
        "behind. "
        "They do estimate VOI in nats, which a question cost needs; the policy network refuses a cost.",
        "- **Adam beats the paper's SGD** (learning rate 0.01, batch 10) on validation at the same epochs.",
        "- **Encodings.** The paper's grayscale image (scaled to its maximum) and the log of the density "
        "tie at "
        f"depth 3; at depth 1 the log image's test regret is {log1['regret']:.3f} against "
        f"{max1['regret']:.3f}: "
        "most depth-1 decisions on the training beliefs are ones where the belief is concentrated and every "
        "question is worth little, and their ranking turns on masses far below a grayscale image's "
        "resolution.",
        "- **At depth T > 1 the first questions score close together.** A first question is scored by the "
        "best "
        "sequence that starts with it, and any first question can be followed by the best sequence's, so "
        "top-1 "
        f"agreement is largely a draw among near-ties ({best3['top1_agreement']:.2f}) while the pick is "
        "within "
        f"1 % of the best in {100 * best3['within_1pct']:.0f} % of decisions and the regret is "
        f"{100 * best3['regret']:.2f} %.",
        "- Depth 1 was trained here on the depth-3 file's depth-1 labels (the same beliefs); the shipped "
        "depth-1 "
        "network is trained on more data (below).",
    )


def closed_loop_runs(d1: dict, d3: dict, d1_before: dict, d3_before: dict, d3_first: dict) -> str:
    """The closed-loop runs behind the evaluation table."""
    return prose(
        "The choice figures count each distinct belief once: every episode starts from the same prior, and "
        "while the cop has seen nothing and the guard's answers agree, the next beliefs are the same in "
        "several "
        f"episodes too, so the {d1['decisions']} depth-1 decisions of seeds "
        f"{d1['seeds'][0]}-{d1['seeds'][1]} "
        f"are {d1['unique_decisions']} distinct beliefs; the last two columns count every decision. Depth 1 "
        "on "
        f"seeds {d1['seeds'][0]}-{d1['seeds'][1]} with the close-range camera likelihood (before it, "
        "`docs/benchmarks/evaluate_depth1_before_close_range.json`: "
        f"{'the same top-1 and distinct beliefs' if _same_choices(d1, d1_before) else 'other choices'}, "
        "regret "
        f"{d1_before['regret']:.4f}) (`python -m sim.evaluate --seed 0 --trials {d1['trials']} --horizon 1 "
        "--json`, "
        "`docs/benchmarks/evaluate_depth1.json`) and depth 3 on seeds "
        f"{d3['seeds'][0]}-{d3['seeds'][1]} (`--horizon 3 --results DIR`, "
        "`docs/benchmarks/evaluate_depth3.json`, "
        "also with the close-range likelihood). The depth-3 run before it covered seeds "
        f"{d3_first['seeds'][0]}-{d3_first['seeds'][1]} only "
        "(`docs/benchmarks/evaluate_depth3_seeds0-19.json`; "
        "before the close-range likelihood, `docs/benchmarks/evaluate_depth3_before_close_range.json`: top-1 "
        f"{d3_before['top1_agreement']:.3f}, normalised regret {d3_before['normalised_regret']:.4f}); its "
        f"episodes are the first of the {d3['trials']}-seed run, decision for decision. The timings of the "
        f"{d3['trials']}-seed run (`cnn_ms` {d3['cnn_ms']:.1f}, `exact_ms` {d3['exact_ms']:,.0f}) are of a "
        "machine running other jobs beside it, not the network's or exact VOI's own."
    )


def _same_choices(a: dict, b: dict) -> bool:
    return (a["top1_agreement"], a["unique_decisions"]) == (b["top1_agreement"], b["unique_decisions"])


def closed_loop_notes(d1: dict, d3: dict, d3_first: dict) -> str:
    mm1, mm3 = d1["baselines"]["most-mass"], d3["baselines"]["most-mass"]
    first = d3_first["baselines"]["most-mass"]["normalised_regret"]
    beats1 = d1["top1_agreement"] > mm1["top1_agreement"]
    return prose(
        f'- **Depth 1: the network {"beats" if beats1 else "does not beat"} "ask about the most belief mass" '
        f"on top-1** ({d1['top1_agreement']:.3f} against {mm1['top1_agreement']:.3f} on "
        f"{d1['unique_decisions']} "
        f"distinct beliefs). On regret its wrong picks cost little ({d1['regret']:.3f} of the best VOI "
        "against "
        f"{mm1['regret']:.3f}), so where both are wrong the network is near the best and the heuristic is "
        "not.",
        f"- **Depth 3**: on seeds {d3['seeds'][0]}-{d3['seeds'][1]} normalised regret "
        f"{d3['normalised_regret']:.3f} against {mm3['normalised_regret']:.3f} for most-mass "
        f"({d3['normalised_regret'] / mm3['normalised_regret']:.2f} of it; the target was at most half), "
        "top-1 "
        f"{d3['top1_agreement']:.3f} against {mm3['top1_agreement']:.3f}, on {d3['unique_decisions']} "
        "distinct "
        f"beliefs. On seeds {d3_first['seeds'][0]}-{d3_first['seeds'][1]} alone it had been "
        f"{d3_first['normalised_regret']:.3f} against {first:.3f} "
        f"({d3_first['normalised_regret'] / first:.2f} of it).",
        "- The science tests (`python -m pytest -m science`, `tests/test_science.py`) hold the shipped "
        "networks "
        "to these figures on held-out beliefs of other evaluation seeds (100-139; `python -m "
        "tests.data.make_science_set`, run on the code before the close-range camera likelihood, so a rerun "
        "now draws slightly different beliefs): depth 1 top-1 within 0.10 and normalised regret within 0.03 "
        "of the figures above, depth 3 normalised regret within 0.03, the grid world's best-camera accuracy "
        "within 0.10 of its own (below); every baseline, and three copies of each network with their weights "
        "shuffled, fail the same check.",
    )


def _best_top1(run: dict) -> tuple[str, float]:
    name = max(run["baselines"], key=lambda n: run["baselines"][n]["top1_agreement"])
    return name, run["baselines"][name]["top1_agreement"]


def _yes(met: bool) -> str:
    return "yes" if met else "**no**"


def targets(d1: dict, d3: dict, s40: dict, d68: dict, tuned: dict) -> str:
    """The deep VOI estimator's targets against what was measured."""
    base1, top1 = _best_top1(d1)
    base68 = _best_top1(d68)[1]
    mm3 = d3["baselines"]["most-mass"]["normalised_regret"]
    t = s40["table"]
    cnn3, exact3, exact1 = t["cnn T=3"], t["exact T=3"], t["exact"]
    within = cnn3["mean_capture_step"] / exact3["mean_capture_step"] - 1
    rows = [
        [f"depth 1, distinct held-out beliefs: top-1 >= {DEPTH1_TOP1} (the paper: {PAPER_TOP1}) and >= "
         f"{ABOVE_BASELINE} above the best baseline", f"top-1 {d1['top1_agreement']:.3f}; {base1} {top1:.3f}",
         f"{_yes(d1['top1_agreement'] >= DEPTH1_TOP1 and d1['top1_agreement'] - top1 >= ABOVE_BASELINE)} "
         "(with "
         f"the 68 questions the shipped network is {d68['top1_agreement']:.3f}, the best baseline "
         f"{base68:.3f}, "
         f"and a network fine-tuned on search episodes {tuned['top1_agreement']:.3f}: "
         "[voi_scaling.md](voi_scaling.md))"],
        ["depth 3: normalised regret <= half the best baseline's",
         f"{d3['normalised_regret']:.3f} against {mm3:.3f} (most-mass)",
         f"{_yes(d3['normalised_regret'] <= mm3 / 2)} ({d3['normalised_regret'] / mm3:.2f} of it)"],
        ["depth 3: top-1 >= 0.90", f"{d3['top1_agreement']:.3f} ({d3['all_decisions']['top1_agreement']:.3f} "
         "counting every decision)", _yes(d3["top1_agreement"] >= 0.90)],
        [f"seeds 0-{s40['episodes_per_scheduler'] - 1}: cnn T=3 catches as often as exact T=3",
         f"{cnn3['capture_rate']:.2f} and {exact3['capture_rate']:.2f} "
         "(`docs/benchmarks/search_seeds40.json`, "
         "before the keep-clear rule)", _yes(cnn3["capture_rate"] >= exact3["capture_rate"])],
        ["... with a mean capture step within 5 % of it",
         f"{cnn3['mean_capture_step']:.1f} against {exact3['mean_capture_step']:.1f} ({100 * within:+.0f} %)",
         _yes(within <= 0.05)],
        ["... and sooner than exact T=1",
         f"{cnn3['mean_capture_step']:.1f} against {exact1['mean_capture_step']:.1f} (standard errors "
         f"{cnn3['sem_steps_to_capture']:.1f} and {exact1['sem_steps_to_capture']:.1f})",
         _yes(cnn3["mean_capture_step"] < exact1["mean_capture_step"])],
    ]  # fmt: skip
    return table(["target", "measured", "met"], rows)


def earlier(q1: dict, q3: dict, s40: dict, cnn: dict) -> str:
    """The runs of 2026-12-14 on the quiet machine, and the 40-seed search table of their day."""
    same = (
        s40["episodes_per_scheduler"]
        - s40["cnn T=3 sooner than exact T=3"]
        - s40["cnn T=3 later than exact T=3"]
    )
    alone = _run(cnn, 3, cnn["best_on_validation"]["3"])["cnn_ms"]
    return prose(
        f"The earlier figures of this section (depth 1 top-1 {q1['top1_agreement']:.3f} on {q1['decisions']} "
        f"decisions, depth 3 {q3['top1_agreement']:.3f} on {q3['decisions']}: "
        "`docs/benchmarks/evaluate_depth1_quiet_2026-12-14.json`, `evaluate_depth3_quiet_2026-12-14.json`) "
        'counted the shared prior once per episode and are the "every decision" column above, on the code of '
        f"their day. In the closed-loop search of that day ({s40['episodes_per_scheduler']} episodes a "
        f"scheduler) the network at depth 3 searched as exact depth 3 did ({same} of "
        f"{s40['episodes_per_scheduler']} episodes with the same capture step, "
        f"{s40['cnn T=3 sooner than exact T=3']} sooner, {s40['cnn T=3 later than exact T=3']} later).",
        f"On that quiet machine the network's time in the closed loop ({q3['cnn_ms']:.2f} ms) was well "
        "above its "
        f"time on its own ({alone:.2f} ms on one thread in `python -m benchmarks cnn`), most likely because "
        "the "
        "simulation's renders and motion predictions between two questions push the network's weights and "
        "buffers out of the CPU caches. A network with half the hidden units was no faster there and "
        "slightly "
        f"worse on validation, so it was not shipped. Exact depth-3 VOI took {q3['exact_ms'] / 1000:.2f} s a "
        f"decision in the same run: the network was {q3['speedup']:.0f} times cheaper.",
    )


def datasize_figure(cnn: dict) -> str:
    runs = len([r for r in cnn["runs"] if r["fraction"] < 1.0])
    return image(
        "docs/datasize.png",
        PAGE,
        f"Agreement and regret against the fraction of the training data ({runs} runs)",
    )


def comparison_split(study: dict) -> str:
    """How the paper's comparison split its episodes (fleming_reward*.json)."""
    s = study["split"]
    val, test = s["validation"], s["test"]
    first, last = study["dataset_seeds"]
    return prose(
        f"{study['beliefs']:,} beliefs (dataset seeds {first}-{last}), split by episode (seed 0 of "
        f"`planning.learned.training`): {len(s['train_seeds'])} training episodes ({s['train_beliefs']:,} "
        f"beliefs), {len(val['seeds'])} validation and {len(test['seeds'])} test"
        + (
            f" ({', '.join(map(str, val['seeds']))}; {', '.join(map(str, test['seeds']))})"
            if len(val["seeds"]) < 5
            else ""
        )
        + f"; validation and test count each distinct belief once ({val['beliefs']:,} and "
        f"{test['beliefs']:,}: "
        "the prior that every episode starts from is one decision in each)."
    )


def _constant_like(study: dict) -> bool:
    """Whether every reward run scores what the constant question scores, on validation and on test."""
    s = study["split"]
    const = (
        s["validation"]["baselines"]["constant"]["top1_agreement"],
        s["test"]["baselines"]["constant"]["top1_agreement"],
    )
    return all(
        (round(r["validation"]["top1_agreement"], 3), round(r["test"]["top1_agreement"], 3))
        == tuple(round(c, 3) for c in const)
        for r in study["reward_runs"]
    )


def comparison20(study: dict, reward: dict, shipped31: dict, shipped40: dict) -> str:
    """What the 20-episode comparison and its closed loop show."""
    s = study["split"]
    val, test = s["validation"], s["test"]
    policy = study["best_policy"]
    best_test = max(test["baselines"], key=lambda n: test["baselines"][n]["top1_agreement"])
    best_val = max(val["baselines"], key=lambda n: val["baselines"][n]["top1_agreement"])
    vt, tt = val["shipped"]["top1_agreement"], test["shipped"]["top1_agreement"]
    bv, bt = val["baselines"][best_val]["top1_agreement"], test["baselines"][best_test]["top1_agreement"]
    learned = "learned no ranking here" if _constant_like(study) else "learned little here"
    return prose(
        f"- **Reward learning, the paper's Fleming formulation, {learned}**: every reward run scores what "
        "the "
        f'constant question ("{s["constant_question"]}") scores or near it, on validation '
        f"({val['baselines']['constant']['top1_agreement']:.3f}) and on test "
        f"({test['baselines']['constant']['top1_agreement']:.3f}): on these beliefs the 62 classes put "
        "nearly "
        "every question of a belief in the same class, so its estimated VOI ranks the questions by their "
        "average level, not by the belief. Quantile class edges, the two-hot target and 128 hidden units did "
        f"not change that in at most 10 epochs on {s['train_beliefs']:,} training beliefs.",
        f"- **Policy learning on the same {len(s['train_seeds'])} episodes** reaches "
        f"{policy['validation']['top1_agreement']:.3f} on validation and "
        f"{policy['test']['top1_agreement']:.3f} "
        f"on test, below the shipped network ({vt:.3f} and {tt:.3f} on the same beliefs), so the shipped "
        "network stays.",
        f"- **The shipped policy network on these unseen episodes**: {tt:.3f} top-1 on {test['beliefs']} "
        "distinct "
        f"test beliefs against the best baseline's {bt:.3f} ({best_test}), {vt:.3f} against {bv:.3f} "
        f"({best_val}) "
        f"on validation: {tt - bt:+.2f} and {vt - bv:+.2f} above the best baseline, against the "
        f"{DEPTH1_TOP1} "
        f"target and the paper's {PAPER_TOP1}. Its top 3 hold the best question on "
        f"{test['shipped']['top3_agreement']:.3f} of the test beliefs.",
        "- **In the closed loop** the reward network agrees with exact VOI on "
        f"{reward['top1_agreement']:.3f} of "
        f"its {reward['unique_decisions']} distinct beliefs (seeds "
        f"{reward['seeds'][0]}-{reward['seeds'][1]}), "
        f"the constant question on {reward['baselines']['constant']['top1_agreement']:.3f}, most-mass on "
        f"{reward['baselines']['most-mass']['top1_agreement']:.3f}; it catches the robber in "
        f"{100 * reward['capture_rate']:.0f} % of the episodes, in {reward['mean_capture_step']:.1f} steps "
        "on "
        f"average against the shipped network's {shipped31['mean_capture_step']:.1f} on the same seeds. The "
        f"shipped network rerun on the current code: {shipped40['top1_agreement']:.3f} on "
        f"{shipped40['unique_decisions']} distinct beliefs of seeds "
        f"{shipped40['seeds'][0]}-{shipped40['seeds'][1]}, "
        f"most-mass {shipped40['baselines']['most-mass']['top1_agreement']:.3f}.",
    )


def _similar(reward: dict, policy: dict) -> bool:
    """'Reward learning performs similarly': within 0.05 of policy learning's test top-1."""
    return reward["test"]["top1_agreement"] >= policy["test"]["top1_agreement"] - 0.05


def comparison100(study: dict, reward: dict, policy_loop: dict, shipped: dict) -> str:
    """What the 100-episode comparison and its closed loop show."""
    test = study["split"]["test"]
    paper = next(r for r in study["reward_runs"] if r["run"] == PAPER_REWARD_RUN)
    best, policy = study["best_reward"], study["best_policy"]
    mm = test["baselines"]["most-mass"]["top1_agreement"]
    above = policy["test"]["top1_agreement"] - mm
    return prose(
        "- **Reward learning, with the paper's 100 episodes**: the paper's settings reach "
        f"{paper['test']['top1_agreement']:.3f} on test, the run best on validation ({best['run']}) "
        f"{best['test']['top1_agreement']:.3f}; most-mass {mm:.3f} and policy learning on the same episodes "
        f"{policy['test']['top1_agreement']:.3f}. In the closed loop it agrees with exact VOI on "
        f"{reward['top1_agreement']:.3f} of its {reward['unique_decisions']} distinct beliefs, against "
        f"most-mass's {reward['baselines']['most-mass']['top1_agreement']:.3f} on the same. The paper's "
        f"{PAPER_TOP1} is {'reached' if best['test']['top1_agreement'] >= PAPER_TOP1 else 'not reached'}, "
        "and "
        '"reward learning performs similarly" to policy learning is '
        f"{'borne out' if _similar(best, policy) else 'not borne out'}.",
        f"- **Policy learning on the same {len(study['split']['train_seeds'])} episodes** reaches "
        f"{policy['test']['top1_agreement']:.3f} on test, against the best baseline's {mm:.3f} (most-mass) "
        "and "
        f"the shipped network's {test['shipped']['top1_agreement']:.3f} on the same beliefs; the "
        f'"+{ABOVE_BASELINE} above the best baseline" half of the depth-1 target is '
        f"{verdict(above >= ABOVE_BASELINE)} on these held-out beliefs ({above:+.3f}), the {DEPTH1_TOP1} is "
        f"{verdict(policy['test']['top1_agreement'] >= DEPTH1_TOP1)}.",
        "- **In the closed loop that candidate** picks the best question on "
        f"{policy_loop['top1_agreement']:.3f} "
        f"of {policy_loop['unique_decisions']} distinct beliefs against the shipped network's "
        f"{shipped['top1_agreement']:.3f} of {shipped['unique_decisions']} (most-mass "
        f"{policy_loop['baselines']['most-mass']['top1_agreement']:.3f} and "
        f"{shipped['baselines']['most-mass']['top1_agreement']:.3f} on the same beliefs): the beliefs of the "
        "search, where the question about the most belief mass is nearly always the best, are few in a "
        "400-step "
        f"file. Its normalised regret there is {policy_loop['normalised_regret']:.4f}, the baseline's "
        f"{policy_loop['baselines']['most-mass']['normalised_regret']:.4f}. The shipped network stays.",
    )


def _episodes(study: dict) -> int:
    s = study["split"]
    return len(s["train_seeds"]) + len(s["validation"]["seeds"]) + len(s["test"]["seeds"])


def learned_summary(d1: dict, d3: dict, q3: dict, study: dict, small: dict) -> str:
    """docs/learned.md's summary of the results page (each figure from the run it names)."""
    mm1, mm3 = d1["baselines"]["most-mass"], d3["baselines"]["most-mass"]
    test = study["split"]["test"]
    paper = next(r for r in study["reward_runs"] if r["run"] == PAPER_REWARD_RUN)
    small_paper = next(r for r in small["reward_runs"] if r["run"] == PAPER_REWARD_RUN)
    beats = "beats" if d1["top1_agreement"] > mm1["top1_agreement"] else "does not beat"
    return prose(
        "Evaluation seeds, never used in training; each distinct belief counted once, the prior that starts "
        f"every episode once ([results](RESULTS.md)). At depth 1 the shipped network picks the exact best "
        f"question on {d1['top1_agreement']:.3f} of {d1['unique_decisions']} distinct beliefs (seeds "
        f"{d1['seeds'][0]}-{d1['seeds'][1]}, `docs/benchmarks/evaluate_depth1.json`; "
        f"{d1['all_decisions']['top1_agreement']:.3f} of the {d1['decisions']} decisions when the shared "
        f"beliefs count once per episode). That {beats} the cheap baseline: the question with the most "
        "belief "
        f"mass scores {mm1['top1_agreement']:.3f} (regret {mm1['regret']:.3f}, against the network's "
        f"{d1['regret']:.3f}). At depth 3 (`docs/benchmarks/evaluate_depth3.json`) its normalised regret is "
        f"{d3['normalised_regret']:.3f} against {mm3['normalised_regret']:.3f} for the best baseline "
        f"(most-mass), top-1 {d3['top1_agreement']:.3f}; the network costs a small share of exact depth-3 "
        "VOI "
        f"({q3['cnn_ms']:.3f} ms against {q3['exact_ms']:.0f} ms a decision on the quiet machine, the run "
        "before: `docs/benchmarks/evaluate_depth3_quiet_2026-12-14.json`). `python -m pytest -m science` "
        "holds "
        "the shipped networks to these figures on held-out beliefs (`tests/data/`), and fails for a copy "
        "with "
        "shuffled weights.",
        "Policy learning (the belief to the best question) beats the paper's reward learning and its "
        "regression head on the same data; Adam beats the paper's SGD. Like for like at depth 1 (the paper's "
        f"reward formulation on the paper's 100 episodes, seeds {study['dataset_seeds'][0]}-"
        f"{study['dataset_seeds'][1]}: `docs/benchmarks/fleming_reward_100.json`): on the {test['beliefs']} "
        f"distinct beliefs of the {len(test['seeds'])} test episodes reward learning (the paper's settings) "
        f"scores {paper['test']['top1_agreement']:.3f} top-1 and the run best on validation "
        f"{study['best_reward']['test']['top1_agreement']:.3f}, against the most-mass question's "
        f"{test['baselines']['most-mass']['top1_agreement']:.3f}; policy learning on the same "
        f"{len(study['split']['train_seeds'])} training episodes scores "
        f"{study['best_policy']['test']['top1_agreement']:.3f} and the shipped network "
        f"{test['shipped']['top1_agreement']:.3f}, against the paper's {PAPER_TOP1}. With "
        f"{_episodes(small)} "
        f"episodes reward learning had scored {small_paper['test']['top1_agreement']:.3f} on "
        f"{small['split']['test']['beliefs']} (`docs/benchmarks/fleming_reward.json`).",
    )
