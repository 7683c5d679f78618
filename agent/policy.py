"""Action selection and composite Q values (paper section 3, equation 1; Algorithm 2)."""

from __future__ import annotations

import torch

from agent.qweb import QOutput

MODES = ("greedy", "epsilon", "softmax")


def _choose(values: torch.Tensor, mask: torch.Tensor, mode: str, epsilon: float,
            temperature: float, generator: torch.Generator | None) -> torch.Tensor:
    """One index per row of ``values`` (B, K) among the allowed entries of ``mask`` (B, K).

    A row with nothing allowed gets index 0.
    """
    mask = mask.clone()
    mask[~mask.any(1), 0] = True
    masked = values.masked_fill(~mask, float("-inf"))  # (B, K)
    if mode == "softmax":
        probs = torch.softmax(masked / temperature, -1)  # (B, K)
        return torch.multinomial(probs, 1, generator=generator).squeeze(1)
    best = masked.argmax(1)  # (B,)
    if mode == "greedy" or epsilon <= 0.0:
        return best
    rand = torch.rand(values.shape[0], generator=generator, device=values.device) < epsilon
    uniform = torch.multinomial(mask.float(), 1, generator=generator).squeeze(1)
    return torch.where(rand, uniform, best)


def select_actions(q: QOutput, mode: str, epsilon: float = 0.0, temperature: float = 1.0,
                   generator: torch.Generator | None = None) -> torch.Tensor:
    """Pick (element, kind, field) per observation, hierarchically (section 3).

    The element comes from Q(s, a_D), then the kind from Q(s, a_C | a_D) of that element, then
    the field from Q(s, a_T | a_D) of that element; every level respects its mask.

    Args:
        q: the network output.
        mode: "greedy", "epsilon" (epsilon-greedy at each level, uniform over allowed actions)
            or "softmax" (sample from softmax(Q / temperature), Algorithm 2).
        epsilon: exploration probability for "epsilon".
        temperature: softmax temperature for "softmax".
        generator: random generator on the device of ``q``.

    Returns:
        (B, 3) long rows (element, kind, field); field is 0 for clicks.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if mode == "softmax" and temperature <= 0.0:
        raise ValueError(f"temperature must be positive, got {temperature}")
    with torch.no_grad():
        rows = torch.arange(q.q_element.shape[0], device=q.q_element.device)
        args = (mode, epsilon, temperature, generator)
        element = _choose(q.q_element.detach(), q.element_mask, *args)  # (B,)
        kind = _choose(q.q_kind.detach()[rows, element], q.kind_mask[rows, element], *args)
        field = _choose(q.q_field.detach()[rows, element], q.field_mask, *args)
        field = torch.where(kind == 1, field, torch.zeros_like(field))
        return torch.stack([element, kind, field], 1)


def composite_q(q: QOutput, actions: torch.Tensor) -> torch.Tensor:
    """Equation 1: Q(s, a_D) + Q(s, a_C | a_D) + [a_C = type] Q(s, a_T | a_D) -> (B,).

    Args:
        q: the network output.
        actions: (B, 3) long rows (element, kind, field).
    """
    rows = torch.arange(actions.shape[0], device=actions.device)
    e, k = actions[:, 0], actions[:, 1]
    f = actions[:, 2].clamp(0, q.q_field.shape[2] - 1)
    q_type = q.q_field[rows, e, f] * (k == 1).to(q.q_field.dtype)
    return q.q_element[rows, e] + q.q_kind[rows, e, k] + q_type


def composite_table(q: QOutput) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Best composite Q per element (B, N), -inf where nothing is allowed, and its kind and field (B, N) each.

    The greedy action is the element with the largest entry, with its kind and field: what a
    policy acts on, where the element head alone (``q_element``) can rank another element first.
    """
    ninf = float("-inf")
    q_t = q.q_field.masked_fill(~q.field_mask[:, None, :], ninf)  # (B, N, F)
    best_t, best_f = q_t.max(-1)  # (B, N)
    click = q.q_kind[..., 0].masked_fill(~q.kind_mask[..., 0], ninf)  # (B, N)
    typed = (q.q_kind[..., 1] + best_t).masked_fill(~q.kind_mask[..., 1], ninf)  # (B, N)
    kind = (typed > click).long()  # (B, N)
    per_element = q.q_element + torch.maximum(click, typed)  # (B, N)
    per_element = per_element.masked_fill(~q.element_mask, ninf)
    return per_element, kind, torch.where(kind == 1, best_f, torch.zeros_like(best_f))


def max_composite_q(q: QOutput) -> torch.Tensor:
    """The largest composite Q (equation 1) over allowed actions -> (B,); 0 where none is allowed."""
    per_element, _, _ = composite_table(q)
    best = per_element.amax(1)  # (B,)
    return torch.where(torch.isfinite(best), best, torch.zeros_like(best))


def best_composite_actions(q: QOutput) -> torch.Tensor:
    """The allowed actions with the largest composite Q -> (B, 3) (for Double DQN targets)."""
    per_element, kind, field = composite_table(q)
    rows = torch.arange(per_element.shape[0], device=per_element.device)
    e = per_element.argmax(1)  # (B,)
    return torch.stack([e, kind[rows, e], field[rows, e]], 1)


def page_key(obs: dict) -> int:
    """A hash of what an observation shows of the page (element text, values and state flags).

    Two observations with the same key look the same to the agent; boxes are left out.
    """
    return hash(tuple(
        (el.get("ref"), el.get("tag"), el.get("text"), el.get("value"), el.get("class"), bool(el.get("checked")),
         bool(el.get("selected")), bool(el.get("focused")), bool(el.get("visible", 1)))
        for el in obs["elements"]))


class NoopMemory:
    """Actions that left the page unchanged, per page state, within one episode.

    The pages are deterministic: an action that changed nothing in a state changes nothing the
    next time either, so a greedy policy that repeats it stalls until the step limit (each
    repeat costs the step penalty and, at gamma 0.9, stalling is worth about as much as
    failing, so the Q values of such a loop are slow to fall below the alternatives).
    ``exclude`` removes the remembered no-ops from the greedy choice.

    With ``loops`` it remembers every action taken, changed page or not: back in a state it has
    been in, a deterministic greedy policy that took the same action again would go round the
    same loop (type into a box, which opens its menu; click the label, which closes it; ...)
    until the step limit.
    """

    def __init__(self, loops: bool = False) -> None:
        """Start an empty memory (``loops``: remember every action taken, not only no-ops)."""
        self.loops = loops
        self.tried: dict[int, set[tuple[int, int, int]]] = {}
        self._last: tuple[int, tuple[int, int, int]] | None = None

    def reset(self) -> None:
        """Forget everything (a new episode)."""
        self.tried.clear()
        self._last = None

    def observe(self, key: int) -> None:
        """The page state after the last action: remember that action if it changed nothing."""
        if self._last is not None and self._last[0] == key:
            self.tried.setdefault(key, set()).add(self._last[1])
        self._last = None

    def acted(self, key: int, action: tuple[int, int, int]) -> None:
        """The action taken in state ``key`` (element, kind, field; field 0 for clicks)."""
        self._last = (key, (int(action[0]), int(action[1]), int(action[2]) if int(action[1]) == 1 else 0))
        if self.loops:
            self.tried.setdefault(key, set()).add(self._last[1])

    def exclude(self, q: QOutput, key: int, row: int = 0) -> QOutput:
        """``q`` with the no-ops remembered for state ``key`` made the worst choices of batch row ``row``."""
        tried = self.tried.get(key)
        if not tried:
            return q
        q_kind, q_field = q.q_kind.clone(), q.q_field.clone()
        for e, k, f in tried:
            if k == 0:
                q_kind[row, e, 0] = NOOP_Q
            else:
                q_field[row, e, f] = NOOP_Q
        return QOutput(q_element=q.q_element, q_kind=q_kind, q_field=q_field, element_mask=q.element_mask,
                       kind_mask=q.kind_mask, field_mask=q.field_mask)


NOOP_Q = -1e6
"""Q given to a remembered no-op: below any real value, still finite."""
