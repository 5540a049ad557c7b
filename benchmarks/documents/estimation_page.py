"""docs/estimation.md's blocks: the filter's costs, the question models, the detector, the motion model's fit
and the belief's calibration, each from the benchmark that measured it."""

from __future__ import annotations

from benchmarks.documents.blocks import image, prose, table

PAGE = "docs/estimation.md"
SIDES = ("behind", "in_front_of", "left_of", "right_of")
BINS = ("0-10", "10-30", "30-100", "100-200")


def costs(e: dict) -> str:
    """`python -m benchmarks estimation`: what the filter's steps cost."""
    return prose(
        f"- **Cost** (`python -m benchmarks estimation --json`, `docs/benchmarks/estimation.json`, the "
        f"{e['grid'][0]} x {e['grid'][1]} grid, one belief): the motion model holds "
        f"{e['transitions']:,} transitions (built in {e['motion_build_ms'] / 1000:.1f} s); a prediction "
        f"step takes {e['predict_ms']:.2f} ms ({e['predict_batch16_5steps_ms']:.0f} ms for 16 beliefs over 5 "
        f"steps), an update {e['update_ms']:.2f} ms, the camera likelihood {e['camera_likelihood_ms']:.2f} "
        "ms "
        f"with a detection and {e['camera_likelihood_no_detection_ms']:.2f} ms without, the detector "
        f"{e['detector']['detect_ms']:.2f} ms a frame, the question set's tables "
        f"{e['query_set_build_ms']:.0f} ms to build."
    )


def question_peaks(q: dict) -> str:
    """`python -m benchmarks questions`: how high each relation's probability reaches."""
    sides = {k: v for k, v in q.items() if k.startswith("max_p:") and k.split(":")[1] in SIDES}
    open_sides = [v for v in sides.values() if v >= 0.5]
    nears = [v for k, v in q.items() if k.startswith("max_p:near:")]
    walled = sorted((v, k.split(":", 1)[1]) for k, v in sides.items() if v < 0.5)
    named = ", ".join(f"'{_relation(k)}' {v:.3f}" for v, k in walled)
    return prose(
        "- **Images** (`python -m benchmarks questions --json`, `docs/benchmarks/questions.json`): the "
        f"paper's 16 in `{q['images'][0]}`, and the testbed's relations of the fridge, the desk and the "
        f"kitchen in `{q['images'][1]}`. A side away from walls peaks at {min(open_sides):.2f}-"
        f"{max(open_sides):.2f} (a landmark's 'near' at {min(nears):.2f}-{max(nears):.2f}); a side against a "
        f"wall or a corner has little floor: {named}, so those questions are worth next to nothing, as they "
        "were in the testbed."
    )


def _relation(key: str) -> str:
    """'right_of:fridge' -> 'right of the fridge'."""
    relation, subject = key.split(":")
    return f"{relation.replace('_', ' ')} the {subject.replace('_', ' ')}"


def question_images(q: dict) -> str:
    captions = (
        f"The paper's {q['questions_paper']} questions",
        f"The testbed's {q['questions_testbed']}: the relations of the fridge, the desk and the kitchen",
    )
    return "\n".join(image(path, PAGE, caption) for path, caption in zip(q["images"], captions, strict=True))


def detector(e: dict) -> str:
    d = e["detector"]
    whole, clipped = d["errors_whole_robber"], d["errors_clipped"]
    return prose(
        f"- **Measured** (`docs/benchmarks/estimation.json`) on {d['frames']:,} seeded {d['width']}x"
        f"{d['height']} frames ({d['positives']} with the robber in the view cone) against MuJoCo ground "
        "truth (`mj_ray` from the camera to the robber's centre, in the 57 deg view, within 3 m): recall "
        f"{d['recall']:.3f}, false-positive rate {d['false_positive_rate']:.3f}. Whole robber "
        f"({whole['detections']} detections): 95th-percentile errors {whole['bearing_deg_p95']:.1f} deg and "
        f"{whole['range_m_p95']:.2f} m; clipped by the image side ({clipped['detections']}): "
        f"{clipped['bearing_deg_p95']:.1f} deg and {clipped['range_m_p95']:.2f} m."
    )


def close_range(c: dict) -> str:
    """`python -m benchmarks close_range`: the detector at arm's length."""
    w, k, g = c["whole"], c["clipped"], c["guessed"]
    low, high = g["true_range_m"]
    return prose(
        "- **Close range** (`python -m benchmarks close_range --json`, `docs/benchmarks/close_range.json`: "
        f"{c['placements']} seeded placements of the robber 0.2-1.0 m ahead of the camera, rendered "
        f"320x240, against MuJoCo's ground truth; {c['visible']} visible, {c['detected']} detected). Errors, "
        f"95th percentile: whole robber ({w['detections']}) {w['bearing_deg_p95']:.2f} deg and "
        f"{w['range_m_p95']:.3f} m; cut by the image side ({k['detections']}) {k['bearing_deg_p95']:.2f} deg "
        f"and {k['range_m_p95']:.3f} m; range guessed ({g['detections']}; true ranges {low:.2f}-{high:.2f} "
        "m) "
        f"{g['bearing_deg_p95']:.1f} deg and {g['range_m_p95']:.2f} m. The far-field likelihood's widths are "
        "several times these, and at 0.1 m cells the Gaussian of the cell's own variance dominates and "
        "spreads its tails over the neighbouring cells. Within 1 m the likelihood is now the cell as it is "
        "(a square seen along the ray: its width along the ray res (|cos| + |sin|)), blurred by the measured "
        "error (each sigma the 95th percentile / 1.96); a guessed range is uniform over the true ranges "
        "rounded outward, with the measured 95th percentile of the bearing as its sigma."
    )


def motion_measured(m: dict) -> str:
    """`python -m benchmarks motion`: the robber's k-step displacements."""
    ks = list(m["k"])
    rms = ", ".join(f"{m['k'][k]['measured']['rms_m']:.2f}" for k in ks)
    first, last = m["seeds"]
    return prose(
        "- **The robber, measured** (`python -m benchmarks motion --json`, `docs/benchmarks/motion.json`: "
        f"`RandomGoalRobber` driven in the MuJoCo world, {last - first + 1} routes, seeds {first}-{last}, "
        f"{m['steps_per_route']} steps of 1 s each, cop parked): RMS k-step displacement {rms} m at k = "
        f"{', '.join(ks)}; it stands still (under 5 cm) in {100 * m['k']['1']['measured']['still']:.0f} % of "
        "single steps. It drives straight legs, so its spread grows about linearly in k before the rooms "
        "bound it; any Markov walk on position grows with sqrt(k)."
    )


def motion_fit(m: dict) -> str:
    fit = m["fit"]
    radii = ", ".join(f"{c['radius']:g}" for c in fit["candidates"])
    losses = ", ".join(f"{c['loss']:.1f}" for c in fit["candidates"])
    predicts = ", ".join(f"{c['predict_ms']:.2f}" for c in fit["candidates"])
    model = {k: m["k"][k]["model"]["rms_m"] for k in ("1", "10", "20", "30")}
    return prose(
        "- **The fit.** Family: stay with probability `stay`, else a uniform jump over the wall-aware disc "
        f"of `radius`. `stay` = the measured fraction of still single steps ({fit['stay']:g}, rounded). The "
        f"radius, among {radii} m within the 2 ms prediction budget, minimises the sum over k = 1..30 of "
        "log(model RMS / measured RMS)^2, the model's RMS taken from point masses on the robber's own cells "
        f"every 10 steps of the same routes. Losses {losses}; predict {predicts} ms: radius "
        f"{fit['radius']:g} "
        f"m. The model is too wide for small k ({model['1']:.2f} m RMS at k = 1) and too narrow for large k "
        f"({model['10']:.2f} at k = 10, {model['20']:.2f} at k = 20, {model['30']:.2f} at k = 30); a wider "
        "disc would break the prediction budget and slow depth-2 VOI."
    )


def _pair(coverage: dict) -> str:
    return f"{coverage['50']:.2f} / {coverage['90']:.2f}"


def before_after_runs(before: dict, after: dict) -> str:
    return prose(
        "- **Before / after** (`python -m benchmarks belief --json`, going on after the capture; before: "
        f"{before['episodes']} seeded episodes x {before['steps_per_episode']} steps on the former filter, "
        "`docs/benchmarks/belief_before.json`; after: `--episodes "
        f"{after['episodes']}`, {after['episodes']} episodes x {after['steps_per_episode']} steps, seeds "
        f"0-{after['episodes'] - 1}, `docs/benchmarks/belief_after.json`). Coverage of the 50 % / 90 % "
        "regions "
        "overall and per bin of steps; after, with the standard error over episodes:"
    )


def before_after(before: dict, after: dict) -> str:
    """The belief's calibration before the fitted walk and after it, by bins of steps."""
    rows = []
    for name in ("exact", "none"):
        for label, run in (("before", before), ("after", after)):
            s = run["schedulers"][name]
            rows.append(
                [
                    name,
                    label,
                    _pair(s["coverage"]),
                    *(_pair(s["coverage_by_steps"][b]) for b in BINS),
                    f"{s['log_score']:.2f}",
                    f"{s['map_error_m']:.2f} m",
                ]
            )
        s = after["schedulers"][name]
        rows.append(
            ["", "(s.e.)", _se(s["coverage_se"]), *(_se(s["coverage_se_by_steps"][b]) for b in BINS), "", ""]
        )
    return table(["scheduler", "", "overall", *BINS, "log score", "MAP err"], rows)


def _se(coverage: dict) -> str:
    return f"{coverage['50']:.3f} / {coverage['90']:.3f}"


def before_after_notes(after: dict) -> str:
    exact, none = after["schedulers"]["exact"], after["schedulers"]["none"]
    by = {
        n: " / ".join(f"{s['log_score_by_steps'][b]:.2f}" for b in BINS)
        for n, s in (("exact", exact), ("none", none))
    }
    return prose(
        f"Log score by bin after: exact {by['exact']}, none {by['none']} (uniform: "
        f"{after['uniform_log_score']:.2f}). The targets are 0.40-0.60 for the 50 % region and 0.85-0.95 for "
        "the 90 % region. In steps 0-10 the belief is the start distribution the robber was drawn from, so "
        f"that bin is calibrated by construction and its deviation is the noise of {after['episodes']} "
        "starts "
        f"(the lone robot's {_pair(none['coverage_by_steps']['0-10'])}, s.e. "
        f"{_se(none['coverage_se_by_steps']['0-10'])})."
    )


TARGETS = {"50": (0.40, 0.60), "90": (0.85, 0.95)}  # the calibration issue's bands for the two regions


def _split(run: dict, name: str) -> str:
    s = run["schedulers"][name]
    before, after = s["coverage_before_capture"], s["coverage_after_capture"]
    return f"{_se(before)} before the capture and {_se(after)} after it"


def _outside(run: dict, name: str) -> list[str]:
    """The coverages of a run that miss their target band, with the side they miss on."""
    s, out = run["schedulers"][name], []
    for when in ("before", "after"):
        for level, (low, high) in TARGETS.items():
            value = s[f"coverage_{when}_capture"][level]
            if not low <= value <= high:
                side = "over" if value > high else "under"
                out.append(
                    f"the {level} % region {when} the capture ({value:.3f}, {side} [{low:.2f}, {high:.2f}])"
                )
    return out


def calibration(after: dict, before: dict) -> str:
    """The belief's calibration on 20 episodes split at the capture, before and after the close-range
    likelihood (belief_close_range_before.json, belief_close_range_after.json)."""
    exact = after["schedulers"]["exact"]
    steps = exact["steps_by_capture"]["before"]
    misses = _outside(after, "exact") + [f"for the lone robot {m}" for m in _outside(after, "none")]
    return prose(
        "- **Calibrated**: `python -m benchmarks belief --json --figure docs/reliability.png` ranks the "
        "robber's true cell under the "
        "belief at every step, and splits the steps at the capture (`coverage_before_capture`, "
        f"`coverage_after_capture`). On {after['episodes']} seeded episodes of {after['steps_per_episode']} "
        f"steps (`--episodes {after['episodes']} --workers 1`, seeds 0-{after['episodes'] - 1}, going on "
        "after "
        f"the capture; {steps} of the {exact['steps']:,} steps come before it), exact VOI: the truth lies "
        f"inside the belief's 50 % / 90 % regions at {_split(after, 'exact')} "
        "(`docs/benchmarks/belief_close_range_after.json`). The same episodes before the close-range "
        f"likelihood (`docs/benchmarks/belief_close_range_before.json`): {_split(before, 'exact')}. The lone "
        f"robot: {_split(after, 'none')} (was {_split(before, 'none')}). Outside the targets (50 %: "
        "0.40-0.60, 90 %: 0.85-0.95): " + ("; ".join(misses) if misses else "none") + ". Mean log "
        f"probability of the true cell: {exact['log_score']:.3f} nats with exact VOI, "
        f"{after['schedulers']['none']['log_score']:.3f} for the lone robot, against "
        f"{exact['uniform_log_score']:.3f} for a uniform belief."
    )


def testbed(asked68: dict, asked16: dict) -> str:
    """The belief benchmark asking the testbed's 68 questions, beside the same run with the 16."""
    return prose(
        "Asking the testbed's 68 questions (`python -m benchmarks belief --json --episodes "
        f"{asked68['episodes']} "
        "--questions testbed`, `docs/benchmarks/belief_testbed.json`), exact VOI: "
        f"{_split(asked68, 'exact')}, log score {asked68['schedulers']['exact']['log_score']:.3f} nats; "
        "with the 16 "
        f"(`docs/benchmarks/belief_keep_clear_turn.json`) {_split(asked16, 'exact')}, log score "
        f"{asked16['schedulers']['exact']['log_score']:.3f}."
    )


def reliability(after: dict) -> str:
    c = after["schedulers"]["exact"]["coverage"]
    return image(
        "docs/reliability.png",
        PAGE,
        f"Coverage against the nominal level, {after['episodes']} episodes (exact VOI: {_pair(c)} at 50 % / "
        "90 %)",
    )


def reliability_before(before: dict) -> str:
    c = before["schedulers"]["exact"]["coverage"]
    return image(
        "docs/reliability_before.png",
        PAGE,
        f"The same before the fitted walk, {before['episodes']} episodes (exact VOI: {_pair(c)})",
    )
