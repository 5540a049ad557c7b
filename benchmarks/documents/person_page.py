"""docs/person.md's blocks: the page a person answers on, and how it keeps pace (web.json, web_flood.json)."""

from __future__ import annotations

from benchmarks.documents.blocks import image, prose, verdict

PAGE = "docs/person.md"


def screenshot(web: dict) -> str:
    return image(web["screenshot"], PAGE, "The security desk page during a search (supervisor view)")


def web(w: dict) -> str:
    """`python -m benchmarks web`: a person's answers in headless Chromium, and the pace of the steps."""
    return prose(
        f"`python -m benchmarks web --json --figure {w['screenshot']}` (`docs/benchmarks/web.json`): a "
        "person's page in headless "
        f"Chromium answers {w['answers']} questions of a {w['steps']}-step run (seed {w['seed']}, one step a "
        "second, a question every 2 steps). From the click to the belief's update to the next overhead frame "
        f"on the page: median {w['click_to_frame_ms_median']:.0f} ms, p95 {w['click_to_frame_ms_p95']:.0f} "
        "ms "
        f"(target {w['latency_target_ms']:.0f} ms: "
        f"{verdict(w['click_to_frame_ms_p95'] <= w['latency_target_ms'])}). The real-time pace while the "
        f"answers come: mean {w['mean_step_s']:.3f} s a step against {w['target_step_s']:g} s (pace error "
        f"{w['pace_error']:.3f}; target {100 * w['pace_target']:g} %: "
        f"{verdict(w['pace_error'] <= w['pace_target'])}), the longest gap {w['max_step_s']:.3f} s, no step "
        f"later than {1000 * w['max_late_s']:.0f} ms."
    )


def web_flood(f: dict) -> str:
    """`python -m benchmarks web_flood`: the answer endpoint flooded with statements."""
    added = f["mean_step_s"] - f["control_mean_step_s"]
    met, control_met = f["pace_error"] <= f["pace_target"], f["control_pace_error"] <= f["pace_target"]
    cause = (
        "and not because of the flood: the same run without a statement misses it too on this machine"
        if not met and not control_met
        else "under the flood"
    )
    return prose(
        "`python -m benchmarks web_flood --json` (`docs/benchmarks/web_flood.json`): a real-time run with a "
        f"person's page flooded through its answer endpoint: {f['statements_sent']} statements "
        f"({f['distinct_statements']} distinct) sent {f['batch']} at a time to a {f['steps']}-step run at "
        "one "
        f"step a second (seed {f['seed']}), the {f['status_counts']['200']} after the first answered 200 "
        f"(median {f['reply_ms_median']:.0f} ms): mean step {f['mean_step_s']:.3f} s (pace error "
        f"{f['pace_error']:.3f}; target {f['pace_target']:g}), the longest gap {f['max_step_s']:.3f} s; the "
        f"same run without a statement: mean step {f['control_mean_step_s']:.3f} s (pace error "
        f"{f['control_pace_error']:.3f}); the filter counted {f['statements_counted']} statements and not "
        f"{f['repeated_statements']} repeated ones. **The target is {verdict(met)}** here, {cause}; the "
        "flood "
        f"adds {added:.3f} s to the mean step. Before the change (issue 20) the same flood stalled the run "
        "and "
        "a cancelled reply crashed it."
    )
