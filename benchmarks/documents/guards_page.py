"""docs/guards.md's blocks: the guards benchmark's tables (benchmarks/guards.py and guards_cost.py render
them) and the paragraphs that read them, each from the runs it names."""

from __future__ import annotations

from benchmarks import guards, guards_cost
from benchmarks.documents.blocks import interval, prose, verdict
from sim.sweeps.statistics import paired_comparison

PAGE = "docs/guards.md"
PROFILES = ("model", "careful", "careless", "coin", "liar", "yes-sayer", "fuzzy", "late")
NAMES = ("default prior", "coin+", "default", "coin+")  # the prior comparison's column names
MODEL_COST = 1.03  # the model guard's target: the learning within 3 % of today's search
LONE_MARGIN = 1.05  # the coin's and the liar's target: within 5 % of the lone robot
COVERAGE = 0.85  # the 90 % region's target coverage while searching
RELIABILITY = 0.1  # the learned reliability's target error
GUARDED = ("model", "careful", "careless", "fuzzy", "late")  # profiles the page calls '... guard'
CALLED = {name: f"{name} guard" for name in GUARDED}


def called(name: str) -> str:
    """How the page names a profile: 'the liar', 'the careful guard'."""
    return f"the {CALLED.get(name, name)}"


def block(figures: dict) -> str:
    return guards.page_block(figures)


def hypotheses(adopted: dict, tried: dict) -> str:
    return "\n".join(guards.hypotheses_comparison(adopted, tried))


def prior(adopted: dict, tried: dict) -> str:
    return "\n".join(guards.hypotheses_comparison(adopted, tried, NAMES))


def cost_table(figures: dict) -> str:
    return "\n".join(guards_cost.table(figures))


def _steps(run: dict, name: str, learning: bool = True) -> float:
    return run["profiles" if learning else "no_learning"][name]["mean_steps_censored"]


def _paired(entry: dict) -> str:
    """'+1.82 steps [-3.12, +6.75], sooner on 9 seeds and later on 8'."""
    return (
        f"{entry['mean_difference']:+.2f} steps {interval(entry['mean_difference_ci95'], '+.2f')}, sooner on "
        f"{entry['wins']} seeds and later on {entry['losses']}"
    )


def _short(entry: dict) -> str:
    return f"{entry['mean_difference']:+.1f} {interval(entry['mean_difference_ci95'], '+.1f')}"


def _learning_cost(run: dict, name: str) -> dict:
    on, off = run["profiles"][name], run["no_learning"][name]
    return paired_comparison(on["capture_steps"], off["capture_steps"])


def validation(v: dict) -> str:
    """The eight hypotheses with shifts against the six levels on the validation seeds."""
    six, eight = v["results"]["six_levels"], v["results"]["eight_with_shifts"]
    sooner = [p for p in PROFILES if eight[p]["mean_steps_censored"] < six[p]["mean_steps_censored"]]
    covered = [p for p in PROFILES if eight[p]["coverage_90"] > six[p]["coverage_90"]]
    later = [p for p in PROFILES if p not in sooner]
    less = [p for p in PROFILES if p not in covered]
    episodes = [r[p]["episodes_with_answers"] for r in (six, eight) for p in PROFILES]
    first, last = v["seeds"]
    return prose(
        f"On validation seeds {first}-{last} (the learning on; "
        "`docs/benchmarks/guards_hypotheses_validation.json`, "
        f"made by a one-off script over `benchmarks.guards`) it caught the robber sooner for {len(sooner)} "
        "of "
        f"the {len(PROFILES)} profiles ({_but(later, eight, six, 'mean_steps_censored', '.1f', ' steps')}) "
        f"and its 90 % region held the truth more often for {len(covered)} "
        f"({_but(less, eight, six, 'coverage_90', '.3f', '')}); the learned reliability's error, averaged "
        f"over the profiles, was {eight['mean_reliability_error']:.3f} against "
        f"{six['mean_reliability_error']:.3f}, over {min(episodes)}-{max(episodes)} episodes a profile."
    )


def _but(names: list[str], eight: dict, six: dict, key: str, spec: str, unit: str) -> str:
    if not names:
        return "all of them"
    return "all but " + ", ".join(
        f"{called(n)}: {eight[n][key]:{spec}}{unit} against {six[n][key]:{spec}}" for n in names
    )


def hypotheses_verdict(six: dict, eight: dict) -> str:
    """Where the eight hypotheses lost to the six on seeds 0-39."""
    lone = six["lone_robot"]["mean_capture_step"]
    worse = []
    for name in PROFILES:
        a, b = _steps(eight, name), _steps(six, name)
        if a > b:
            past = ", past the lone robot's by more than 5 %" if a > LONE_MARGIN * lone else ""
            worse.append(f"{called(name)} ({a:.1f} against {b:.1f}{past})")
    errors = [
        f"{n} {eight['profiles'][n]['reliability_error']:.3f} against "
        f"{six['profiles'][n]['reliability_error']:.3f}"
        for n in ("model", "yes-sayer")
    ]
    return prose(
        f"With the eight the search is slower for {', '.join(worse)} (the lone robot: {lone:.1f}); the "
        f"reliability error, eight against six, is {'; '.join(errors)}, so the six levels stay the default."
    )


def long_search(v: dict) -> str:
    """The model guard's long search on validation seed 110, with either set and without learning."""
    first = v["seeds"][0]
    at = 110 - first
    six, eight = v["results"]["six_levels"], v["results"]["eight_with_shifts"]
    return prose(
        "Looking at one of the model guard's long searches (seed 110 of the validation seeds: "
        f"{six['model']['capture_steps'][at]} steps learning with the six levels, "
        f"{eight['model']['capture_steps'][at]} with the eight, "
        f"{six['model (no learning)']['capture_steps'][at]} "
        "without; `python -m sim.run --seed 110 --questions paper --learn-guard --metrics m.json`) shows why "
        "learning costs a guard who answers as modelled, with either set: a true answer that the belief "
        'thought unlikely (the first, "inside the library?" yes) is likelier under the coin and the liar '
        "hypotheses than under the model, so the trust falls before the camera has confirmed anything, and "
        "the answers after it count for less."
    )


def prior_intro(forty: dict) -> str:
    return prose(
        f"The coin's 90 % coverage ({forty['profiles']['coin']['coverage_90']:.3f} on seeds "
        f"{forty['first_seed']}-{forty['first_seed'] + forty['seeds'] - 1}) is short of {COVERAGE:g} because "
        "the prior trusts the first answers. The natural fix is a prior with more weight off the model."
    )


def prior_validation(v: dict) -> str:
    """The two priors against the default on the validation seeds (guards_prior_validation.json)."""
    results = v["results"]
    five = [p for p in results["default"] if p in PROFILES]
    steps = {
        k: [results[k][p]["mean_steps_censored"] for p in five] for k in ("default", "coin+", "hostile+")
    }
    beat = {
        k: sum(a < b for a, b in zip(steps[k], steps["default"], strict=True)) for k in ("coin+", "hostile+")
    }
    coin_first = [n for n, a, b in zip(five, steps["coin+"], steps["hostile+"], strict=True) if a < b]
    others = [n for n in five if n not in coin_first]
    priors = v["priors"]
    return prose(
        f"- **Validation.** Seeds {v['seeds']}, the learning on, {len(five)} profiles ({', '.join(five)}): "
        "`docs/benchmarks/guards_prior_validation.json`, made by a one-off script over `benchmarks.guards`. "
        f"Two priors were tried against the default ({_weights(priors['default'])} on c = -1.1 ... 1.1): "
        f'"coin+" ({_weights(priors["coin+"])}) and "hostile+" ({_weights(priors["hostile+"])}).',
        f"- Coin+ was sooner than the default for {beat['coin+']} of the {len(five)}, hostile+ for "
        f"{beat['hostile+']}; coin+ was sooner than hostile+ for {len(coin_first)} of the {len(five)}"
        + (f" (all but {', '.join(called(n) for n in others)})" if others else "")
        + ", so coin+ went to the test.",
    )


def _weights(prior: list[float]) -> str:
    return ", ".join(f"{w:g}" for w in prior)


def prior_result(adopted: dict, tried: dict, v: dict) -> str:
    """What coin+ did on seeds 0-99, against the rule fixed before the run."""
    coin, model = tried["profiles"]["coin"], tried["profiles"]["model"]
    pays = 100 * (_steps(tried, "model") / _steps(tried, "model", False) - 1.0)
    lone = tried["lone_robot"]["mean_capture_step"]
    behind = [n for n in PROFILES if _steps(tried, n) > LONE_MARGIN * lone]
    missed = [sum("not met" in line for line in guards.targets(f)) for f in (adopted, tried)]
    return prose(
        f"- **The result.** The coin's coverage {'passes' if coin['coverage_90'] >= COVERAGE else 'misses'} "
        f"{COVERAGE:g} ({coin['coverage_90']:.3f}), but the model guard pays {pays:.1f} % "
        f"({model['mean_steps_censored']:.1f} steps learned against {_steps(tried, 'model', False):.1f} "
        "trusted). "
        + _behind(tried, behind, lone)
        + f"{_count(missed[1]).capitalize()} targets are missed instead of {_count(missed[0])}, so the "
        "default stays.",
        f"- **The lesson.** Once more, {_seed_count(v['seeds'])} validation seeds chose what "
        f"{tried['seeds']} test seeds "
        "refuted: the default's validation figure for the coin "
        f"({v['results']['default']['coin']['mean_steps_censored']:.1f} steps) was one of its unlucky "
        "draws. The "
        "trade is real, as both runs show: prior weight off the model buys the coin's coverage with the "
        "model "
        "guard's steps.",
    )


def _behind(run: dict, names: list[str], lone: float) -> str:
    """'The coin (60.0) falls behind the lone robot's 52.7 by more than 5 %. '"""
    if not names:
        return f"No guard falls behind the lone robot's {lone:.1f} by more than 5 %. "
    who = ", ".join(f"{called(n)} ({_steps(run, n):.1f})" for n in names)
    verb = "falls" if len(names) == 1 else "fall"
    return f"{who[0].upper()}{who[1:]} {verb} behind the lone robot's {lone:.1f} by more than 5 %. "


def _seed_count(span: str) -> int:
    """'100-139' -> 40."""
    first, last = (int(x) for x in span.split("-"))
    return last - first + 1


def _count(n: int) -> str:
    words = ("none", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten")
    return words[n] if n < len(words) else str(n)


def model_reading(hundred: dict) -> str:
    p = hundred["profiles"]
    careless = p["careless"]
    return prose(
        "For a guard who answers as the model does with other rates, it comes out near that guard's "
        f"accuracy (careless {careless['accuracy_by_model']:.3f} against {careless['accuracy']:.3f} on seeds "
        f"0-{hundred['seeds'] - 1}, coin {p['coin']['accuracy_by_model']:.3f}, liar "
        f"{p['liar']['accuracy_by_model']:.3f}). For a guard who does not, it is the nearest the filter's "
        "one-parameter family comes."
    )


def hundred_intro(forty: dict, hundred: dict) -> str:
    """Why the benchmark was run on 100 seeds too, and how it extends the 40."""
    on, off = forty["profiles"]["model"], forty["no_learning"]["model"]
    cost = _learning_cost(forty, "model")
    episodes = [r["episodes_with_answers"] for r in forty["profiles"].values()]
    runs = hundred["seeds"] * (2 * len(hundred["profiles"]) + 1)
    return prose(
        f"Forty seeds leave the targets on the search noisy. The learning cost for the model guard, "
        f"{100 * (on['mean_steps_censored'] / off['mean_steps_censored'] - 1):.1f} % above, is a paired "
        f"difference whose 95 % interval {_includes(cost)} 0, and it rests on a few long searches. The "
        f"reliability figures rest on {min(episodes)}-{max(episodes)} episodes a profile. So the benchmark "
        f"was run on seeds 0-{hundred['seeds'] - 1} as well: `python -m benchmarks guards --json --seeds "
        f"{hundred['seeds']} --workers 2 --results DIR > docs/benchmarks/guards_seeds0-99.json`, {runs:,} "
        "episodes. Its first 40 seeds are the run above, figure for figure: a `--seeds 40` run on the same "
        "results folder remade `docs/benchmarks/guards.json` unchanged, apart from the timings."
    )


def _includes(entry: dict) -> str:
    low, high = entry["mean_difference_ci95"]
    return "includes" if low <= 0 <= high else "excludes"


def cost_intro(c: dict) -> str:
    guards_ = sorted({e["guard"] for e in c["episodes"]}, key=PROFILES.index)
    return prose(
        "`python -m benchmarks guards_cost --json --workers 2 --results DIR > "
        "docs/benchmarks/guards_cost.json`. "
        "This runs the decision VOI (valued in seconds of search saved; the default scheduler then) with "
        f"`question_cost` {c['question_cost_s']:g} s. It covers seeds {c['first_seed']}-"
        f"{c['first_seed'] + c['seeds'] - 1}, the paper's 16 questions, and {len(guards_)} guards "
        f"({', '.join(guards_)}), each with the learning on and off ({len(c['episodes'])} episodes). A "
        "question "
        "is asked only when its value exceeds the cost. With the learning on, that value is computed with "
        "the learned reliability. Below, the share of question periods with a question, before step "
        f"{c['after_step']} and after it (in the episodes still searching), and the mean steps (an "
        "uncaptured "
        f"episode counts {c['steps']}):"
    )


def cost_notes(c: dict, forty: dict) -> str:
    on, off, after = c["learning"], c["no_learning"], c["after_step"]
    return prose(
        "- **The coin: asked "
        f"{'less' if on['coin']['asked_share_after'] < off['coin']['asked_share_after'] else 'more'}.** "
        f"After step {after} the cop asks it in {on['coin']['asked_share_after']:.3f} of the periods with "
        "the "
        f"learning, against {off['coin']['asked_share_after']:.3f} trusting it fully. In the run without a "
        "cost, "
        "the filter gave the coin a reliability of "
        f"{forty['profiles']['coin']['reliability_after_answers_median']:.3f} after ten answers (median, "
        "seeds "
        "0-39), so its answers are still worth something.",
        f"- **The liar: still asked.** The cop asks the liar in {on['liar']['asked_share_after']:.3f} of the "
        f"periods after step {after}, and it should: a guard learned to answer against the model is "
        "informative, with the answer turned round.",
        f"- **The model guard.** The cop asks it in {on['model']['asked_share_before']:.3f} of the periods "
        "of the "
        f"first {after} steps with the learning against {off['model']['asked_share_before']:.3f} without: "
        "its "
        "doubted first answers push the questions' values below the cost. Here the learning costs it "
        f"{on['model']['mean_steps_censored']:.1f} steps against {off['model']['mean_steps_censored']:.1f} "
        "(without "
        f"a cost: {_steps(forty, 'model'):.1f} against {_steps(forty, 'model', False):.1f}).",
    )


def _vs_lone(run: dict, name: str, learning: bool = True) -> dict:
    return run["profiles" if learning else "no_learning"][name]["vs_lone_robot"]


def _trusted_wrong(forty: dict) -> str:
    off, on = forty["no_learning"], forty["profiles"]
    lone = forty["lone_robot"]["mean_capture_step"]
    liar_off = _vs_lone(forty, "liar", False)
    wins = ", ".join(
        f"{called(n)} {_vs_lone(forty, n)['wins']} against {_vs_lone(forty, n)['losses']}"
        for n in ("coin", "careless")
    )
    return (
        "- A filter that trusts a bad guard fully is confidently wrong: without the learning, the liar's and "
        "the coin's 90 % regions miss the robber at many of the searching steps (the no-learning coverage "
        f"column, {off['liar']['coverage_90']:.3f} and {off['coin']['coverage_90']:.3f}), and the liar's "
        f"searches take longer than the lone robot's (seed by seed later on {liar_off['losses']} of "
        f"{liar_off['seeds']}, paired mean {_short(liar_off)} steps). With the learning the liar's coverage "
        "is "
        f"{on['liar']['coverage_90']:.3f} (target {COVERAGE:g}: "
        f"{verdict(on['liar']['coverage_90'] >= COVERAGE)}) "
        f"and its mean {_steps(forty, 'liar'):.1f} against the lone robot's {lone:.1f}; the coin's mean is "
        f"{_steps(forty, 'coin'):.1f} and its coverage {on['coin']['coverage_90']:.3f}. The seed-paired "
        "comparisons in the JSON (`vs_lone_robot`) are less kind than the means: learned, the liar is sooner "
        f"than the lone robot on {_vs_lone(forty, 'liar')['wins']} seeds and later on "
        f"{_vs_lone(forty, 'liar')['losses']} (paired {_short(_vs_lone(forty, 'liar'))}), {wins}; the model "
        f"guard {_short(_vs_lone(forty, 'model'))}, the careful guard {_short(_vs_lone(forty, 'careful'))}."
    )


def _clear(entry: dict) -> bool:
    low, high = entry["mean_difference_ci95"]
    return high < 0 or low > 0


def _beat_lone(forty: dict, hundred: dict) -> str:
    lone = forty["lone_robot"]["mean_capture_step"]
    on = [n for n in PROFILES if _steps(forty, n) < lone]
    off = [n for n in PROFILES if forty["no_learning"][n]["mean_steps_censored"] < lone]
    clear = [
        n for n in PROFILES if _clear(_vs_lone(hundred, n)) and _vs_lone(hundred, n)["mean_difference"] < 0
    ]
    told = ", ".join(
        f"{called(n)} {_short(_vs_lone(hundred, n))}" for n in ("liar", "coin", "careless", "yes-sayer")
    )
    return (
        f"- On seeds 0-39, {len(on)} of the {len(PROFILES)} profiles' means beat the lone robot's "
        f"({lone:.1f}) "
        f"with the learning on, and {len(off)} without it"
        + (
            f" (not {', '.join(called(n) for n in PROFILES if n not in off)})"
            if len(off) < len(PROFILES)
            else ""
        )
        + f". On seeds 0-{hundred['seeds'] - 1}, seed by seed against the lone robot with the learning on: "
        f"{told}; clearly sooner (the interval below zero): {', '.join(called(n) for n in clear) or 'none'}."
    )


def _model_cost(forty: dict, hundred: dict) -> str:
    parts = []
    for run in (forty, hundred):
        on, off = _steps(run, "model"), _steps(run, "model", False)
        parts.append(
            f"on seeds 0-{run['seeds'] - 1} the model guard's mean is {on:.2f} steps with the learning "
            "against "
            f"{off:.2f} without ({100 * (on / off - 1):.1f} %; target within 3 %: "
            f"{verdict(on <= MODEL_COST * off)}), "
            f"seed by seed {_paired(_learning_cost(run, 'model'))}"
        )
    return (
        f"- **The cost of the learning for the model guard.** {parts[0][0].upper()}{parts[0][1:]}; "
        f"{parts[1]}. The prior puts 0.4 of the weight on hypotheses other than the model: a true answer "
        "that the belief thought unlikely moves more of it there before the camera confirms anything, so "
        "the answers after it count for less, and a search ends after a few answers."
    )


def _others_cost(forty: dict, hundred: dict) -> str:
    def paired(name: str) -> str:
        c = _learning_cost(hundred, name)
        return (
            f"{_steps(hundred, name):.1f} steps learned against {_steps(hundred, name, False):.1f} trusted "
            f"({c['mean_difference']:+.1f} {interval(c['mean_difference_ci95'], '+.1f')})"
        )

    careless = hundred["profiles"]["careless"], hundred["no_learning"]["careless"]
    return (
        f"- **The learning and the careless guard and the yes-sayer.** On seeds 0-{hundred['seeds'] - 1}, "
        f"careless takes {paired('careless')} and the yes-sayer {paired('yes-sayer')}; on seeds 0-39, "
        f"careless {_steps(forty, 'careless'):.1f} against {_steps(forty, 'careless', False):.1f} and the "
        f"yes-sayer {_steps(forty, 'yes-sayer'):.1f} against {_steps(forty, 'yes-sayer', False):.1f}. "
        "Trusting "
        "a guard who is right 70 % of the time as if they were the model gives a differently calibrated "
        f"belief (90 % coverage {careless[1]['coverage_90']:.3f} trusted against "
        f"{careless[0]['coverage_90']:.3f} "
        "learned) and a bolder search."
    )


def _known(run: dict, name: str, key: str = "known_cells_after_answers_median") -> float:
    return run["profiles"][name][key]


def _why_targets(forty: dict, hundred: dict) -> list[str]:
    def both(name: str, key: str) -> str:
        return f"{_known(forty, name, key):.3f} ({_known(hundred, name, key):.3f})"

    learned = "reliability_after_answers_median"
    return [
        "- **Which reliability targets fail, and why** (seeds 0-39, seeds 0-99 in brackets). The liar, the "
        "inference: with the cells known, the six hypotheses learn the liar to "
        f"{both('liar', 'known_cells_after_answers_median')} "
        "after ten answers; the filter, which must also infer where the robber was, reaches "
        f"{both('liar', learned)}. "
        "The most hostile hypothesis has accuracy 0.033, so the floor of the hypotheses is not what keeps it "
        "from the target: an answer can only be judged wrong once the camera has shown where the robber was "
        "not.",
        "- The yes-sayer, the hypotheses: even with the cells known the six hypotheses learn "
        f"{both('yes-sayer', 'known_cells_after_answers_median')}, error "
        f"{both('yes-sayer', 'known_cells_error')}: "
        "no level c describes a guard who errs on one side only. The model reads the yes-sayer's answers as "
        f"{both('yes-sayer', 'accuracy_by_model')}; the filter learns {both('yes-sayer', learned)}. The "
        "eight "
        "hypotheses with shifts were made for this guard and did not help the search (above).",
        "- The fuzzy guard, both: it draws the rooms larger and softer than the filter, so by the filter's "
        "model its answers are right less often than its own view says: "
        f"{both('fuzzy', 'accuracy_by_model')} "
        f"against {forty['profiles']['fuzzy']['accuracy']:.3f}. With the cells known the hypotheses learn "
        f"{both('fuzzy', 'known_cells_after_answers_median')}; the filter {both('fuzzy', learned)} (error "
        f"{both('fuzzy', 'reliability_error')}).",
        f"- The coin's coverage, {both('coin', 'coverage_90')} against {COVERAGE:g}, is about the same on "
        "both "
        "seed sets, so it is a property of the filter, not noise. The coin is one of the six hypotheses "
        f"exactly, and with the cells known ten of its answers teach {_known(forty, 'coin'):.3f}. The miss "
        "comes "
        "from the steps before the camera has contradicted enough answers; reaching the target faster needs "
        "more prior weight off the model, and the model guard pays for that weight.",
    ]


def _timings(forty: dict) -> str:
    t = forty["timing"]
    return (
        f"- The timings in the JSON (`timing`) are of the `--seeds {forty['seeds']}` run on the shared "
        "machine. "
        f"The learning filter's update: {t['trust_update_ms']:.2f} ms with the camera and "
        f"{t['trust_answer_ms']:.2f} ms with an answer, against {t['update_ms']:.2f} ms without the "
        "learning. "
        f"Its prediction is one sparse product with {t['hypotheses']} columns instead of one "
        f"({t['trust_predict_ms']:.1f} ms against {t['predict_ms']:.1f} ms). Exact VOI with the learned "
        f"likelihoods takes {t['exact_voi_decision_trusting_ms']:.1f} ms a decision against "
        f"{t['exact_voi_decision_ms']:.1f} ms, because it rebuilds its tables at each decision. The cnn "
        "scheduler ignores the learned reliability, so its speed is unchanged."
    )


def figures_say(forty: dict, hundred: dict) -> str:
    """docs/guards.md's reading of the two runs (seeds 0-39 and 0-99)."""
    return prose(
        _trusted_wrong(forty),
        _beat_lone(forty, hundred),
        _model_cost(forty, hundred),
        _others_cost(forty, hundred),
        *_why_targets(forty, hundred),
        _timings(forty),
    )
