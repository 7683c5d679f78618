"""Can the shallow encoding alone pick the oracle's next action? A linear probe on its features.

Usage: python benchmarks/shallow_separability.py --task social-media-all [--seeds 300] [--out DIR]

Walks the oracle's path on ``--seeds`` episodes (with a wrong click first 15% of the time, so
that "undo" states appear too) and keeps, for every state, the input of QWeb's shallow element
FC (each element's word-level similarities summed over fields, with the mean over its siblings
appended; ``QWeb.shallow_q``). One weight vector is fitted by a softmax over the allowed
elements of each state (the oracle's element is the label) on 80% of the states; the accuracy
on the other 20% says how much of the task a linear score of the shallow features can solve,
before any RL. Writes ``DIR/shallow_separability_<task>.json``.
"""

from __future__ import annotations

import argparse
import json
import random
from pathlib import Path

import torch

from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation
from browser_env import get_task, make_env
from trainers.evaluation.bench import machine


def collect(task: str, seeds: int, detour: float = 0.15) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(states, elements, features) inputs of the shallow FC, (states, elements) masks, labels."""
    config = QWebConfig(shallow=True)
    net = QWeb(config)
    captured: list[torch.Tensor] = []
    net.shallow_element_fc.register_forward_hook(lambda _m, inputs, _o: captured.append(inputs[0][0]))
    rng = random.Random(0)
    feats, masks, labels = [], [], []
    env = make_env(task)
    try:
        for seed in range(seeds):
            obs, _ = env.reset(seed=seed)
            for _ in range(get_task(task).max_steps):
                action = env.unwrapped.oracle_action()
                if action is None:
                    break
                batch = collate([encode_observation(obs, Vocabulary(), config)])
                net.shallow_q(batch)
                feats.append(captured.pop())
                masks.append(batch.element_mask[0])
                labels.append(action["element"])
                buttons = [i for i, el in enumerate(obs["elements"]) if el["tag"] == "button" and i != labels[-1]]
                if buttons and rng.random() < detour:  # a wrong click on another button instead
                    action = {"element": rng.choice(buttons), "kind": 0, "field": 0}
                obs, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    break
    finally:
        env.close()
    n = max(f.shape[0] for f in feats)
    x = torch.zeros(len(feats), n, feats[0].shape[1])
    m = torch.zeros(len(feats), n, dtype=torch.bool)
    for i, (f, k) in enumerate(zip(feats, masks, strict=True)):
        x[i, : f.shape[0]], m[i, : k.shape[0]] = f, k
    return x, m, torch.tensor(labels)


def fit_probe(x: torch.Tensor, m: torch.Tensor, y: torch.Tensor, steps: int = 1500) -> dict[str, float]:
    """Fit one linear score on 80% of the states; accuracy of its argmax on both parts."""
    split = int(0.8 * len(y))
    w = torch.zeros(x.shape[2], requires_grad=True)
    opt = torch.optim.Adam([w], lr=0.05)
    for _ in range(steps):
        loss = torch.nn.functional.cross_entropy((x[:split] @ w).masked_fill(~m[:split], -1e9), y[:split])
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        hit = ((x @ w).masked_fill(~m, -1e9).argmax(1) == y).float()
    return {"train_accuracy": round(hit[:split].mean().item(), 4), "heldout_accuracy": round(hit[split:].mean().item(), 4)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="social-media-all")
    ap.add_argument("--seeds", type=int, default=300)
    ap.add_argument("--out", default="results/social_media_all")
    args = ap.parse_args()
    torch.manual_seed(0)
    x, m, y = collect(args.task, args.seeds)
    row = {"task": args.task, "seeds": args.seeds, "states": len(y), **fit_probe(x, m, y), "machine": machine()}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"shallow_separability_{args.task}.json").write_text(json.dumps(row, indent=1) + "\n")
    print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
