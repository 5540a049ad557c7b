"""The oracle for a person's run: the same episode re-run offline through the simulated human's path,
each reply given as that human's answer at the step where the person's reply came."""

from __future__ import annotations

from estimation.queries import Query
from estimation.semantic import question_text
from sim.environments.episode import Episode


class FixedHuman:
    """A simulated human who gives one answer to whatever is asked."""

    def __init__(self, answer: bool | None) -> None:
        self.value = answer

    def answer(self, query: Query, robber_xy: tuple[float, float]) -> bool | None:
        return self.value


def replies_by_step(episode: Episode, metrics: dict) -> dict[int, tuple[int, bool]]:
    """Step -> (question index, answer) of every reply that changed the belief (a statement is the
    answer to the question it states)."""
    out: dict[int, tuple[int, bool]] = {}
    replies = [(q["answer_step"], q["question"], q["answer"]) for q in metrics["questions"]]
    for s in metrics["statements"]:
        parsed = s["parsed"]
        replies.append((s["step"], question_text(parsed["relation"], parsed["subject"]), parsed["positive"]))
    for step, text, answer in replies:
        if answer is None or step >= metrics["steps"]:
            continue
        assert step not in out, "the oracle replays one reply per step"
        out[step] = (episode.queries.index(text), answer)
    return out


def replay(episode: Episode, metrics: dict) -> dict:
    """The metrics of the offline re-run of `metrics`' seed and steps."""
    replies = replies_by_step(episode, metrics)
    episode.reset(metrics["seed"])
    for k in range(metrics["steps"]):
        if k in replies:
            index, answer = replies[k]
            episode.human = FixedHuman(answer)
            episode.step(index)
        else:
            episode.step(None)
    return episode.result().metrics()
