"""docs/RESULTS.md's grid-world paragraphs (the paper's sections 2, 4 and 5), from
docs/gridworld/results.json, which `python -m sim.experiments gridworld --json` writes."""

from __future__ import annotations

import itertools

from benchmarks.documents.blocks import image, prose, table

PAGE = "docs/RESULTS.md"
AGREE = ("cnn_policy", "most_mass", "amdp_mass", "amdp", "uncertain", "constant", "random")
TARGET_ACCURACY = 0.90


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:.0f} minutes"


def study(g: dict) -> str:
    """What the study runs, and how long its stages took (`timing_s`, `timing_s_earlier`)."""
    z = g["sizes"]
    first, data = g["timing_s_earlier"][0], g["timing_s_earlier"][1]
    return prose(
        f"`sim.experiments` generates the paper's {z['data_episodes'] * z['data_steps']:,} time steps of "
        "exact "
        f"VOI labels ({z['data_episodes']} episodes of {z['data_steps']} steps; each camera's false alarms "
        "drawn "
        "from 15 +/- 5 % per episode), trains policy and reward learning (and each on 0.4-1.0 of the data), "
        f"learns the AMDP from {z['amdp_episodes'] * z['amdp_steps']:,} simulated steps, and runs "
        f"{z['loop_seeds']} closed-loop seeds of {z['loop_steps']} steps per scheduler; every stage goes "
        "through "
        "the sweep runner (`--workers`, `--ray`). It writes `docs/gridworld/results.json` and the figures. "
        "The "
        f"stages were made on these days: {', '.join(f'{k} {v}' for k, v in g['stages_made'].items())}. The "
        f"whole study took {_minutes(first['total'])} on the 2-core machine with the dataset reused, the "
        "dataset "
        f"itself {_minutes(data['data'])}, and the last closed loop {_minutes(g['timing_s']['closed loop'])} "
        "(`timing_s`, `timing_s_earlier`)."
    )


def labels(g: dict) -> str:
    lab = g["agreement"]["labels"]
    return prose(
        f"The labels are near-ties at {lab['near_ties']:.2f} of the {lab['steps']:,} steps (the best and "
        "second-best camera within 1 %), and the myopic and 4-step-ahead best cameras differ at "
        f"{lab['myopic_best_differs']:.2f} of them (`agreement.labels`)."
    )


def agreement_intro(g: dict) -> str:
    a = g["agreement"]
    return prose(
        "**Decision agreement with the baselines** (`agreement` in the JSON): every scheduler's pick on the "
        f"distinct beliefs of the held-out episodes ({a['decisions']:,} steps; the uniform prior that starts "
        f"each one counted once: {a['beliefs']:,} beliefs) against exact VOI 4 steps ahead. The normalised "
        "regret is (best - pick) / (best - worst) of the six cameras' VOI on each belief, averaged over the "
        "beliefs whose cameras differ: 0 for the best camera, 1 for the worst, whatever the belief's scale "
        "of "
        "VOI. The plain regret is a share of the best camera's VOI, small for everyone at depth 4 (the first "
        "cameras' values lie close together, as at Fleming's depth 3). `constant` is the camera most often "
        f"best on the training episodes (camera {a['constant_camera']}); `random` is a camera drawn "
        "uniformly, "
        "its expected figures computed exactly."
    )


def _nr(g: dict, name: str, spec: str = ".4f") -> str:
    return format(g["agreement"]["rows"][name]["normalised_regret"], spec)


def agreement_notes(g: dict) -> str:
    rows = g["agreement"]["rows"]
    rivals = [n for n in rows if n != "cnn_policy"]
    best = min(rivals, key=lambda n: rows[n]["normalised_regret"])
    beats = all(rows["cnn_policy"]["normalised_regret"] < rows[n]["normalised_regret"] for n in rivals)
    ratio = rows["cnn_policy"]["normalised_regret"] / rows[best]["normalised_regret"]
    return prose(
        f"- **The policy network {'beats every baseline' if beats else 'does not beat every baseline'}**: "
        f"normalised regret {_nr(g, 'cnn_policy')} against {_nr(g, best)} for the strongest, `{best}` "
        f"({ratio:.2f} of it), top-1 {rows['cnn_policy']['top1_agreement']:.3f} against "
        f"{rows[best]['top1_agreement']:.3f}.",
        f"- The mass heuristic against the others: `uncertain` {_nr(g, 'uncertain', '.3f')}, the stronger "
        f"AMDP {_nr(g, 'amdp_mass', '.3f')}, the paper's AMDP {_nr(g, 'amdp', '.3f')}; `constant` "
        f"{_nr(g, 'constant', '.3f')} against a random camera's {_nr(g, 'random', '.3f')}.",
    )


def amdp(g: dict) -> str:
    a, m = g["amdp"], g["amdp_mass"]
    first = m["rounds"][0]
    return prose(
        f"**The AMDP** (section 5.2): features (MAP cell, entropy in 100 bins over [0, ln 270]) = "
        f"{a['feature_states']:,} states; the MDP learned from random-camera episodes (seeds 2000-2199, the "
        f"scene's rates): {a['transitions']:,} transitions, {a['learned_states']:,} states seen; rewards 1 "
        "/ H'^2 "
        f"for a move to a lower entropy bin, -1 / H'^2 otherwise; discount {a['discount']:g}; value "
        "iteration "
        f"({a['value_iterations']} sweeps); an unseen state takes the action of the nearest seen entropy "
        "bin of "
        "its MAP cell.",
        "**The stronger AMDP** (`MassFeatures` in `planning/planners/amdp.py`; `gridworld_amdp_mass.npz`, "
        "shipped "
        "in `assets/models/`; `--scheduler amdp --model assets/models/gridworld_amdp_mass.npz`): features "
        "that "
        f"carry the decision, the belief mass on each camera's patch in {len(m['mass_edges']) + 1} bins "
        "(edges "
        f"{', '.join(f'{e:g}' for e in m['mass_edges'])}) = {m['feature_states']:,} states; the reward of a "
        "step "
        "is the entropy decrease it brought, H(b) - H(b'), averaged over the simulated steps of each (state, "
        f"camera); discount {m['discount']:g}. The same budget and seeds as the paper's AMDP "
        f"({m['transitions']:,} transitions) in {len(m['rounds'])} rounds: the first with "
        f"{first['explored_by']}, "
        "each later one on the beliefs of the policy solved on every step so far, a random camera at 0.2 of "
        f"the steps; {m['learned_states']:,} states seen ({first['learned_states']:,} after the first "
        "round); value "
        f"iteration ({m['value_iterations']} sweeps); an unseen state takes the action of the seen state "
        "nearest "
        "in bins. Its settings were set before any run and not tuned.",
    )


def loop_intro(g: dict) -> str:
    z = g["sizes"]
    return prose(
        f"**Closed loop**: {z['loop_seeds']} seeds (0-{z['loop_seeds'] - 1}) x {z['loop_steps']} steps per "
        "scheduler, the scene's rates, the same target walk for every scheduler on a seed; means over the "
        "steps of a run, then the mean over seeds with its 95 % t interval."
    )


def figures(g: dict) -> str:
    captions = {
        "gridworld_entropy.png": "Mean entropy over the closed loop's steps",
        "gridworld_map_error.png": "Mean MAP error over the closed loop's steps",
        "gridworld_map_error_distribution.png": "The distribution of the MAP error",
        "gridworld_degradation.png": "Best-camera accuracy against the fraction of the training data",
    }
    return "\n".join(image(f"docs/gridworld/{name}", PAGE, captions.get(name, name)) for name in g["figures"])


def _pct(x: float) -> str:
    return f"{100 * x:+.1f} %"


def _confusions(g: dict, key: str) -> str:
    c = g[key]["confusions"]
    return f"{100 * c['share_5_6']:.1f} % of the {c['errors']} errors"


def paper_table(g: dict, cnn: dict) -> str:
    """The paper's claims about the grid world beside what the study measured."""
    pol, rew = g["policy_test"], g["reward_test"]
    deg = g["degradation"]
    reward_acc = [v["accuracy"] for v in deg["reward"].values()]
    monotone = all(a <= b for a, b in itertools.pairwise(reward_acc))
    f3 = {
        r["run"]: r["test"]["top1_agreement"] for r in cnn["runs"] if r["depth"] == 3 and r["fraction"] == 1.0
    }
    pairs = sorted(pol["confusions"]["pairs"].items(), key=lambda kv: -kv[1])[:3]
    loop = g["paired"]["cnn_policy - amdp"]
    rows = [
        [g["paper"]["policy_accuracy"],
         f"**no**: best-camera accuracy {g['reward_accuracy']:.3f} against policy learning's "
         f"{g['policy_accuracy']:.3f} on held-out steps (within 1 %: {rew['within_1pct']:.3f} "
         "against "
         f"{pol['within_1pct']:.3f}); in Fleming at depth 3 test top-1 {f3['reward adam']:.3f} against "
         f"{f3['policy adam']:.3f} (`docs/benchmarks/cnn.json`)"],
        [g["paper"]["confusions"], f"**no**: {_confusions(g, 'policy_test')} of the policy network "
         f"({_confusions(g, 'reward_test')} of the reward network) are between 5 and 6; the most common "
         "pairs: "
         + ", ".join(f"{k} ({v})" for k, v in pairs)],
        [g["paper"]["degradation"],
         f"for policy learning {deg['policy']['0.4']['accuracy']:.3f} at 0.4 of the data and "
         f"{deg['policy']['1.0']['accuracy']:.3f} at all of it; reward learning "
         f"{min(reward_acc):.3f}-{max(reward_acc):.3f}, {'monotone' if monotone else 'not monotone'}"],
        [g["paper"]["closed_loop"], f"{_pct(loop['entropy']['relative'])} entropy and "
         f"{_pct(loop['map_error']['relative'])} MAP error, paired on {loop['entropy']['difference']['n']} "
         "seeds, "
         f"lower on {loop['entropy']['wins']} and {loop['map_error']['wins']} of them"],
    ]  # fmt: skip
    return table(["the paper", "here"], rows)


def _pair(entry: dict, spec: str) -> str:
    d = entry["difference"]
    low, high = d["ci95"]
    return f"{d['mean']:{spec}} [{low:{spec}}, {high:{spec}}]"


def targets(g: dict) -> str:
    pol, lab = g["policy_test"], g["agreement"]["labels"]
    mm, am = g["paired"]["cnn_policy - most_mass"], g["paired"]["cnn_policy - amdp_mass"]
    vs_amdp, vs_exact = g["paired"]["cnn_policy - amdp"], g["paired"]["cnn_policy - exact"]
    exact_map = g["schedulers"]["exact"]["mean_map_error"]["mean"]
    below = all(vs_amdp[k]["difference"]["ci95"][1] < 0 for k in ("entropy", "map_error"))
    met_both = min(g["policy_accuracy"], g["reward_accuracy"]) >= TARGET_ACCURACY
    return prose(
        f"- Best-camera accuracy >= {TARGET_ACCURACY} for both formulations: "
        f"**{'met' if met_both else 'not met'}** "
        f"(policy {g['policy_accuracy']:.3f}, reward {g['reward_accuracy']:.3f}). {lab['near_ties']:.2f} of "
        "the "
        "steps are near-ties, where the pick is right within 1 % but may not be the very best (the policy "
        f"network's pick is within 1 % of the best at {pol['within_1pct']:.3f} of the held-out steps and "
        "among "
        f"its top 3 at {pol['top3']:.3f}).",
        "- The network beats every baseline (issue 19: a target is met only so): on the held-out beliefs "
        f"normalised regret {_nr(g, 'cnn_policy')} against {_nr(g, 'most_mass')} for most-mass; in the "
        "closed "
        f"loop against most-mass the CNN's mean entropy differs by {_pair(mm['entropy'], '+.3f')} nats "
        "(lower on "
        f"{mm['entropy']['wins']} of {mm['entropy']['difference']['n']} seeds) and its MAP error by "
        f"{_pair(mm['map_error'], '+.3f')} m; against the stronger AMDP {_pair(am['entropy'], '+.3f')} nats, "
        f"lower on {am['entropy']['wins']} seeds.",
        f"- CNN below AMDP in mean entropy and MAP error: **{'met' if below else 'not met'}**, intervals in "
        "the "
        "paired table above.",
        f"- CNN within 5 % of exact VOI: the means differ by {_pct(vs_exact['entropy']['relative'])} in "
        "entropy "
        f"and {_pct(vs_exact['map_error']['relative'])} in MAP error; the MAP error's paired interval "
        "reaches "
        f"{_pct(vs_exact['map_error']['difference']['ci95'][1] / exact_map)}.",
        f"- The whole experiment within 60 minutes: {_minutes(g['timing_s_earlier'][0]['total'])} with the "
        f"dataset reused, plus {_minutes(g['timing_s_earlier'][1]['data'])} for the dataset.",
        f"- The CNN's per-decision time and exact VOI's side by side: {g['cnn_ms']:.2f} ms against "
        f"{g['exact_ms']:.2f} ms ({g['exact_ms'] / g['cnn_ms']:.0f} times cheaper). In the grid world, 6^4 "
        "open-loop sequences are cheap; the network's worth is Fleming's 16^3.",
    )


def amdp_discussion(g: dict) -> str:
    a, m = g["amdp"], g["amdp_mass"]
    visits = a["transitions"] / (a["learned_states"] * 6)
    return prose(
        "**What the AMDP is and is not.** The paper's AMDP is far behind every informed rule on the held-out "
        f"beliefs (normalised regret {_nr(g, 'amdp', '.3f')}, against {_nr(g, 'most_mass')} for the mass "
        "heuristic). Its features do not carry the decision: the MAP cell and the entropy say where the "
        "belief "
        "peaks and how spread it is, not how its mass lies over the six patches, which is what decides whose "
        f"report is worth most. Its {a['transitions']:,} exploration steps reach {a['learned_states']:,} of "
        "its "
        f"{a['feature_states']:,} feature states, about {visits:.0f} visits per (state, camera) pair seen; "
        "its "
        "reward ranks the next state's entropy bin (scaled by 1 / H'^2) rather than the information a step "
        f"gains, and with discount {a['discount']:g} the policy is close to greedy on those noisy one-step "
        "rewards. The paper calls its AMDP hand-tuned and stationary and reports it only as worse than the "
        "CNN.",
        "The stronger AMDP changes each of these: the patch masses as features, the entropy decrease as the "
        "reward, exploration where its own policy goes. On the held-out beliefs that takes its normalised "
        f"regret from {_nr(g, 'amdp', '.3f')} to {_nr(g, 'amdp_mass', '.3f')}. It still falls short of the "
        "mass "
        "heuristic whose features it is built on: a few bins a patch lose the small differences of mass that "
        f"decide between two cameras, {m['learned_states']:,} of its {m['feature_states']:,} states are "
        "seen, "
        "and one step's entropy decrease is a noisy reward for a choice whose worth shows over several "
        "steps.",
    )
