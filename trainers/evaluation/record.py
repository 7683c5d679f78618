"""Recording episodes of a policy: screenshots, a JSONL trace and an HTML report per episode.

Layout of ``out_dir``::

    index.html                 links to every episode with its outcome
    episode_000/
        step_00.png ...        the page before each step (and final.png after the last)
        trace.jsonl            one line per step: instruction, tree summary, action,
                               top Q-values per head and of the composite actions
                               (what the greedy policy ranks), reward, potential
        report.html            the screenshots with the chosen element outlined
                               (images embedded as base64: the file stands alone)
"""

from __future__ import annotations

import base64
import html
import json
import logging
import os
from pathlib import Path
from typing import Any

import torch

from agent.policy import composite_table
from browser_env.elements import ELEMENT_ATTRIBUTES
from trainers.evaluation.rollout import describe_action

logger = logging.getLogger(__name__)

TOP_K = 3
KIND_NAMES = ("click", "type")


def summarize_elements(obs: dict) -> list[dict[str, Any]]:
    """The element tree the agent read, compactly: every element with its non-empty words and set flags.

    Each row: index (what an action's ``element`` names), ref, depth, tag, then each text
    attribute the agent embeds that is not empty (text cut to 40 characters) and each state flag
    that is set (``visible`` only when an element is hidden), so a failure can be read off the trace.
    """
    out = []
    for i, el in enumerate(obs["elements"]):
        row: dict[str, Any] = {"index": i, "ref": int(el["ref"]), "depth": int(el["depth"]), "tag": el["tag"]}
        for key in ELEMENT_ATTRIBUTES[1:]:
            if el.get(key):
                row[key] = str(el[key])[:40]
        for flag in ("checked", "selected", "focused", "acted"):
            if el.get(flag):
                row[flag] = 1
        if not el.get("visible", 1):
            row["visible"] = 0
        out.append(row)
    return out


def top_q_values(q: Any, obs: dict, action: dict, k: int = TOP_K) -> dict[str, Any]:
    """The best allowed entries of each Q head (batch of one).

    Args:
        q: ``agent.QOutput`` for the observation.
        obs: the observation (for element tags and texts).
        action: the chosen action; kind and field heads are shown for its element.
        k: entries per head.

    Returns:
        ``{"element": [...], "kind": [...], "field": [...]}``, each a list of
        ``{"index", "label", "q"}`` best first.
    """
    def top(values: torch.Tensor, mask: torch.Tensor, labels: list[str]) -> list[dict[str, Any]]:
        masked = values.masked_fill(~mask, float("-inf"))
        n = int(mask.sum())
        best = torch.topk(masked, min(k, n)).indices.tolist() if n else []
        return [{"index": int(i), "label": labels[i], "q": round(float(values[i]), 4)} for i in best]

    elements = obs["elements"]
    el_labels = [f"{e['tag']} {str(e.get('text') or e.get('id') or '')[:24]}".strip() for e in elements]
    n = len(elements)
    e = min(int(action["element"]), max(n - 1, 0))
    fields = [f"{f['key']}={f['value']}" for f in obs["fields"]]
    n_fields = len(fields)
    per_element, kind, field = composite_table(q)
    acts = [(f"type {fields[int(field[0, i])]} into " if int(kind[0, i]) == 1 and fields else "click ") + el_labels[i]
            for i in range(n)]
    return {
        # What the greedy action is chosen by (equation 1: element + kind + field heads, best per element).
        "action": top(per_element[0, :n], torch.isfinite(per_element[0, :n]), acts),
        "element": top(q.q_element[0, :n], q.element_mask[0, :n], el_labels),
        "kind": top(q.q_kind[0, e], q.kind_mask[0, e], list(KIND_NAMES)),
        "field": top(q.q_field[0, e, :n_fields], q.field_mask[0, :n_fields], fields) if n_fields else [],
    }


def _to_jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_to_jsonable(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def record_episode(env: Any, policy: Any, seed: int, folder: Path) -> dict[str, Any]:
    """Run and record one episode.

    Args:
        env: the task's environment (the unwrapped env exposes ``page``).
        policy: a ``trainers.evaluation.rollout.Policy``; if it has ``decide(obs, info)``
            (``GreedyPolicy``) the trace holds the Q-values it acted on.
        seed: episode seed.
        folder: the episode folder (created).

    Returns:
        ``{seed, success, reward, steps, folder}``.
    """
    folder.mkdir(parents=True, exist_ok=True)
    page = env.unwrapped.page
    if hasattr(policy, "begin"):
        policy.begin(seed)
    obs, info = env.reset(seed=seed)
    instruction = {"utterance": obs["utterance"], "fields": [dict(f) for f in obs["fields"]]}
    rows: list[dict[str, Any]] = []
    total, done, step = 0.0, False, 0
    with (folder / "trace.jsonl").open("w") as trace:
        while not done:
            shot = f"step_{step:02d}.png"
            page.screenshot(path=str(folder / shot))
            q_top = None
            if hasattr(policy, "decide"):  # GreedyPolicy: acts as in `qweb eval`, no-op memory included
                action, q = policy.decide(obs, info)
                q_top = top_q_values(q, obs, action)
            else:
                action = policy.act(env, obs, info)
            action = {k: int(v) for k, v in dict(action).items()}
            index = action["element"]
            element = obs["elements"][index] if 0 <= index < len(obs["elements"]) else None
            potential = float(info["potential"])
            tree = summarize_elements(obs)  # the tree the action was chosen in
            obs, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            done = terminated or truncated
            row = {
                "step": step,
                "instruction": instruction,
                "elements": tree,
                "action": action,
                "action_text": describe_action(action, element, instruction["fields"]),
                "element_bbox": None if element is None else [float(x) for x in element["bbox"]],
                "q_top": q_top,
                "reward": round(float(reward), 6),
                "potential_before": potential,
                "potential": float(info["potential"]),
                "invalid_action": info.get("invalid_action"),
                "terminated": bool(terminated),
                "truncated": bool(truncated),
                "success": bool(info["success"]),
                "screenshot": shot,
            }
            trace.write(json.dumps(_to_jsonable(row)) + "\n")
            rows.append(row)
            step += 1
    page.screenshot(path=str(folder / "final.png"))
    result = {"seed": seed, "success": bool(info["success"]), "reward": round(total, 6), "steps": step}
    write_report(folder, instruction, rows, result)
    return {**result, "folder": folder.name}


def _embed(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def write_report(folder: Path, instruction: dict, rows: list[dict], result: dict) -> None:
    """Write ``report.html``: every step's screenshot with the chosen element outlined."""
    esc = html.escape
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>episode</title><style>",
        "body{font-family:sans-serif;margin:1em} .step{display:flex;gap:1.5em;margin:1em 0;"
        "border-top:1px solid #ccc;padding-top:1em} .shot{position:relative;flex:none}"
        " .shot img{display:block} .box{position:absolute;border:3px solid #e0115f;"
        "box-sizing:border-box;pointer-events:none} table{border-collapse:collapse;font-size:90%}"
        " td,th{padding:2px 6px;text-align:left} .ok{color:#080} .bad{color:#b00}",
        "</style></head><body>",
        f"<h1>{esc(instruction['utterance'])}</h1>",
        "<p>fields: " + ", ".join(f"<b>{esc(f['key'])}</b>={esc(f['value'])}" for f in instruction["fields"]) + "</p>",
        f"<p class='{'ok' if result['success'] else 'bad'}'>seed {result['seed']}: "
        f"{'success' if result['success'] else 'failure'}, reward {result['reward']}, {result['steps']} steps</p>",
    ]
    for row in rows:
        box = ""
        if row["element_bbox"] is not None:
            x, y, w, h = row["element_bbox"]
            box = f"<div class='box' style='left:{x}px;top:{y}px;width:{w}px;height:{h}px'></div>"
        q_html = ""
        if row["q_top"]:
            q_html = "<table><tr><th>head</th><th>best</th><th>Q</th></tr>" + "".join(
                f"<tr><td>{head}</td><td>{esc(entry['label'])}</td><td>{entry['q']:.3f}</td></tr>"
                for head, entries in row["q_top"].items()
                for entry in entries
            ) + "</table>"
        parts.append(
            f"<div class='step'><div class='shot'><img src='{_embed(folder / row['screenshot'])}'>{box}</div>"
            f"<div><h3>step {row['step']}: {esc(row['action_text'])}</h3>"
            f"<p>reward {row['reward']}, potential {row['potential_before']:.2f} &rarr; {row['potential']:.2f}"
            + (f", invalid: {esc(str(row['invalid_action']))}" if row["invalid_action"] else "")
            + f"</p>{q_html}</div></div>"
        )
    parts.append(
        f"<div class='step'><div class='shot'><img src='{_embed(folder / 'final.png')}'></div>"
        "<div><h3>final page</h3></div></div></body></html>"
    )
    tmp = folder / "report.html.tmp"
    tmp.write_text("\n".join(parts))
    os.replace(tmp, folder / "report.html")


def record(env: Any, policy: Any, episodes: int, out_dir: str | os.PathLike, seed: int = 0) -> list[dict[str, Any]]:
    """Record ``episodes`` episodes (seeds ``seed + i``) into ``out_dir``.

    Args:
        env: the task's environment.
        policy: the policy to record (see :func:`record_episode`).
        episodes: number of episodes.
        out_dir: output folder (created).
        seed: seed of the first episode.

    Returns:
        One ``{seed, success, reward, steps, folder}`` per episode; ``index.html`` links them.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    results = [record_episode(env, policy, seed + i, out / f"episode_{i:03d}") for i in range(episodes)]
    links = "".join(
        f"<li><a href='{r['folder']}/report.html'>{r['folder']}</a>: seed {r['seed']}, "
        f"{'success' if r['success'] else 'failure'}, reward {r['reward']}, {r['steps']} steps</li>"
        for r in results
    )
    (out / "index.html").write_text(f"<!doctype html><meta charset='utf-8'><ul>{links}</ul>")
    logger.info("recorded %d episodes in %s", len(results), out)
    return results
