"""The TD update against a plain reference of its mathematics, on a fixed book-flight-form-like batch.

``qweb_td_loss`` packs elements, buckets the biLSTM and shares the next batch's preparation
between the target and online nets (issue #19); none of that may change the numbers. The
reference below is the paper's network written one observation at a time, without padding or
batching: field and element encodings (section 4.1), the biLSTM over the tree and over the tree
reversed, the context matrix M, the shallow encodings with sibling means and their gates
(equations 2 and 3), centred heads, the composite Q (equation 1), then the double-DQN target
clipped to ``value_clip``, ``gamma ** n_steps`` and the done mask, and the Huber loss. Loss, Q
values and every parameter's gradient must agree to float tolerance; a reference with any one
rule changed must not.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from types import SimpleNamespace

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from agent import QWeb, QWebConfig, Vocabulary, collate, encode_observation
from agent.encoding import N_FLAGS, N_SHALLOW, EncodedObs
from trainers.dqn.learner import qweb_td_loss
from trainers.run.config import DQNConfig

# book-flight-form/se-ar's network and learning rule (trainers/presets), a smaller word table.
MODEL = QWebConfig(vocab_size=2000, shallow=True, centered_heads=True, value_match=True, min_word_count=1)
DQN = DQNConfig(batch_size=16, gamma=0.9, n_steps=3, value_clip=1.0, double_q=True)
RTOL, ATOL = 1e-5, 1e-6
CITIES = ("Mahe Island", "Ivano-Frankivsk", "Abu Dhabi", "Oslo", "Rome", "Lima", "Cairo", "Hobart")


# ----------------------------------------------------------------- the batch --
def _element(ref: int, parent: int, tag: str, text: str = "", **attrs: object) -> dict:
    el = {"ref": ref, "parent": parent, "depth": 0, "tag": tag, "text": text, "value": "", "id": "", "class": "",
          "name": "", "type": "", "placeholder": "", "aria_label": "", "checked": 0, "selected": 0, "focused": 0,
          "visible": 1, "leaf": int(tag not in ("div", "form")), "acted": 0,
          "bbox": np.zeros(4, dtype=np.float32)}
    el.update(attrs)
    return el


def flight_form(rng: np.random.Generator) -> dict:
    """A book-flight-form page: three labelled boxes, some filled, maybe a city menu or the open calendar."""
    origin, dest = rng.choice(CITIES, 2, replace=False)
    day = int(rng.integers(1, 29))
    date = f"01/{day:02d}/2026"
    fields = ({"key": "from", "value": str(origin)}, {"key": "to", "value": str(dest)}, {"key": "date", "value": date})
    els = [_element(0, -1, "div", id="area"), _element(1, 0, "div", id="form"),
           _element(2, 1, "h2", "Book Your One-Way Flight")]
    ref = 3
    for label, box, value in (("From", "flight-from", origin), ("To", "flight-to", dest),
                              ("Departure Date", "datepicker", date)):
        els.append(_element(ref, 1, "div", class_="field"))
        els.append(_element(ref + 1, ref, "label", label))
        typed = str(value if rng.random() < 0.4 else rng.choice(CITIES)) if rng.random() < 0.5 else ""
        els.append(_element(ref + 2, ref, "input", id=box, type="text", placeholder="City or airport", value=typed))
        ref += 3
    if rng.random() < 0.3:  # an autocomplete menu under the last box
        els += [_element(ref + i, ref - 3, "li", str(c)) for i, c in enumerate(rng.choice(CITIES, 3, replace=False))]
        ref += 3
    if rng.random() < 0.35:  # the calendar: 42 more elements, book-flight-form's longest trees
        cal = ref
        els += [_element(cal, 9, "div", id="calendar", class_="calendar open"),
                _element(cal + 1, cal, "div", "January 2026", class_="cal-title"),
                _element(cal + 2, cal, "div", class_="cal-days")]
        els += [_element(cal + 3 + d, cal + 2, "button", str(d + 1), type="button", aria_label=f"01/{d + 1:02d}/2026")
                for d in range(31)]
        ref = cal + 34
    els.append(_element(ref, 1, "div", class_="actions"))
    els.append(_element(ref + 1, ref, "button", "Search", id="search", type="button"))
    for el in els:  # the "class" key, as the observation spells it
        if "class_" in el:
            el["class"] = el.pop("class_")
    return {"utterance": "", "fields": fields, "elements": tuple(els)}


def fixed_sample(model_config: QWebConfig = MODEL, size: int = DQN.batch_size, seed: int = 0) -> SimpleNamespace:
    """A replay sample of ``size`` transitions between encoded flight-form pages (n-step rewards, some done)."""
    rng = np.random.default_rng(seed)
    vocab = Vocabulary(model_config.vocab_size)
    encode = lambda: encode_observation(flight_form(rng), vocab, model_config)  # noqa: E731
    obs, next_obs = [encode() for _ in range(size)], [encode() for _ in range(size)]
    actions = []
    for o in obs:  # half of them typing into a box
        boxes = np.flatnonzero(o.type_allowed.numpy()) if rng.random() < 0.5 else []
        e = int(rng.choice(boxes if len(boxes) else np.flatnonzero(o.element_allowed.numpy())))
        kind = int(len(boxes) > 0)
        actions.append([e, kind, int(rng.integers(o.n_fields)) if kind else 0])
    return SimpleNamespace(obs=obs, next_obs=next_obs, actions=torch.tensor(actions),
                           rewards=torch.tensor(rng.uniform(-0.3, 1.0, size), dtype=torch.float32),
                           dones=torch.tensor(rng.random(size) < 0.25, dtype=torch.float32))


# ------------------------------------------------ the reference, one page at a time --
def _lstm(lstm: torch.nn.LSTM, x: torch.Tensor) -> torch.Tensor:
    """``lstm`` over one sequence (T, I) -> (T, H), whatever its batch_first."""
    out, _ = lstm(x[None] if lstm.batch_first else x[:, None])
    return out[0] if lstm.batch_first else out[:, 0]


def _mean_embedding(model: QWeb, ids: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean embedding of the non-padding ids of each row of ``ids`` (..., T) -> (..., d) (zeros where
    there are none), and whether the row has any."""
    present = (ids != 0).float()  # (..., T)
    total = (model.embedding(ids.long()) * present[..., None]).sum(-2)
    count = present.sum(-1, keepdim=True)
    return total / count.clamp(min=1), count[..., 0] > 0


def reference_q(model: QWeb, o: EncodedObs, rule: dict) -> dict[str, torch.Tensor]:
    """QWeb's Q values of one encoded page: (n,) element, (n, 2) kind, (n, F) field, and the masks."""
    c = model.config
    n, nf = o.n_elements, o.n_fields
    keys, _ = _mean_embedding(model, o.key_tokens)  # (F, d)
    values, _ = _mean_embedding(model, o.value_tokens)
    fields = F.relu(model.field_fc(torch.cat([keys, values], -1)))  # (F, h)
    per_attribute, nonempty = _mean_embedding(model, o.element_tokens)  # (n, A, d), (n, A)
    words = (per_attribute * nonempty[..., None]).sum(1) / nonempty.sum(1, keepdim=True).clamp(min=1)  # (n, d)
    p = torch.softmax(fields @ model.field_attention, 0)  # (F,)
    pos = o.overlap_pos.long()  # (M, 2) element, field of each overlap word
    overlap = (o.overlap_weight * p[pos[:, 1]])[:, None] * model.embedding(o.overlap_token.long())  # (M, d)
    cond = torch.zeros(n, c.embedding_dim).index_add(0, pos[:, 0], overlap)  # E_C: (n, d)
    held = (o.value_field >= 0).float()[:, None]
    x = torch.cat([cond, words, o.element_flags[:, :N_FLAGS].float(), held], -1)
    fwd = _lstm(model.lstm_forward, x)
    bwd = _lstm(model.lstm_backward, x.flip(0)).flip(0)  # the tree read from its last element
    enc = torch.tanh(model.element_fc(torch.cat([fwd, bwd], -1)))  # (n, h)
    m = enc @ fields.T  # (n, F)
    holds = torch.stack([o.value_field == f for f in range(nf)], -1).float()
    m = m + model.value_match_weight * holds
    rows = F.pad(m, (0, c.max_fields - nf))
    q_element = model.element_q_fc(rows)[:, :nf].sum(-1)
    q_kind = model.kind_q_fc(torch.cat([rows, enc], -1))
    # Shallow encodings: each cell's features and their mean over the element's siblings.
    s = torch.zeros(n, nf, N_SHALLOW)
    sp = o.shallow_pos.long()
    s[sp[:, 0], sp[:, 1], sp[:, 2]] = o.shallow_value
    parent = o.parent.long()
    siblings = (parent[:, None] == parent[None, :]) & (parent[:, None] >= 0) & ~torch.eye(n, dtype=torch.bool)
    sib_mean = siblings.float() @ s.reshape(n, -1) / siblings.sum(1, keepdim=True).clamp(min=1)  # (n, F * S)
    matrix = torch.cat([s, sib_mean.reshape(n, nf, -1) * rule["siblings"]], -1)  # (n, F, 2S)
    sh_el = torch.tanh(model.shallow_element_fc(matrix.sum(1))).squeeze(-1) * model.shallow_element_scale
    sh_f = torch.tanh(model.shallow_field_fc(matrix.sum(0))).squeeze(-1) * model.shallow_field_scale
    gu, gv = torch.sigmoid(model.gate_u), torch.sigmoid(model.gate_v)
    q_element = q_element * (1 - gu) + sh_el * gu  # equation 2
    q_field = m * (1 - gv) + sh_f[None, :] * gv  # equation 3
    kind_mask = torch.stack([o.element_allowed, o.element_allowed & o.type_allowed & (nf > 0)], -1)
    q_kind = q_kind - (q_kind * kind_mask).sum(-1, keepdim=True) / kind_mask.sum(-1, keepdim=True).clamp(min=1)
    q_field = q_field - q_field.mean(-1, keepdim=True)
    return {"element": q_element, "kind": q_kind, "field": q_field, "kind_mask": kind_mask,
            "allowed": o.element_allowed}


def composite(q: dict, e: int, k: int, f: int) -> torch.Tensor:
    """Equation 1."""
    return q["element"][e] + q["kind"][e, k] + (q["field"][e, f] if k == 1 else 0.0)


def best_action(q: dict) -> tuple[int, int, int]:
    """The allowed (element, kind, field) of the largest composite Q."""
    best, arg = -float("inf"), (0, 0, 0)
    for e in range(len(q["element"])):
        if not q["allowed"][e]:
            continue
        f = int(q["field"][e].argmax())
        for k in (0, 1):
            if q["kind_mask"][e, k] and (v := float(composite(q, e, k, f))) > best:
                best, arg = v, (e, k, f if k else 0)
    return arg


def reference_loss(model: QWeb, target: QWeb, sample: SimpleNamespace, dqn: DQNConfig,
                   **changes: float) -> tuple[torch.Tensor, torch.Tensor]:
    """The Huber TD loss of one batch and the Q of its taken actions, page by page.

    ``changes`` alter one rule (``siblings``: weight of the sibling means; ``n_steps``; ``clip``)
    for the test that this reference tells a changed rule apart.
    """
    rule = {"siblings": 1.0, "n_steps": dqn.n_steps, "clip": dqn.value_clip, **changes}
    q_taken = torch.stack([composite(reference_q(model, o, rule), *a) for o, a in
                           zip(sample.obs, sample.actions.tolist(), strict=True)])
    with torch.no_grad():
        next_value = []
        for o in sample.next_obs:
            action = best_action(reference_q(model, o, rule))  # double DQN: the online net picks
            next_value.append(composite(reference_q(target, o, rule), *action))  # the target values
        clipped = torch.stack(next_value).clamp(-rule["clip"], rule["clip"])
        td_target = sample.rewards + dqn.gamma ** rule["n_steps"] * (1.0 - sample.dones) * clipped
    return F.smooth_l1_loss(q_taken, td_target), q_taken


# ------------------------------------------------------------------------ tests --
def networks(seed: int = 0) -> tuple[QWeb, QWeb]:
    """An online net with non-trivial weights (gates half open) and a target a step away from it."""
    torch.manual_seed(seed)
    model = QWeb(MODEL)
    with torch.no_grad():
        for p in model.parameters():
            p.add_(0.05 * torch.randn_like(p))
        model.embedding.weight[0].zero_()
    target = copy.deepcopy(model)
    with torch.no_grad():
        for p in target.parameters():
            p.add_(0.02 * torch.randn_like(p))
    return model, target.requires_grad_(False)


def grads(model: QWeb, loss: torch.Tensor) -> dict[str, torch.Tensor]:
    """Every parameter's gradient of ``loss`` (zeros where it has none)."""
    params = dict(model.named_parameters())
    got = torch.autograd.grad(loss, list(params.values()), allow_unused=True)
    return {name: torch.zeros_like(p) if g is None else g for (name, p), g in zip(params.items(), got, strict=True)}


@pytest.fixture(autouse=True, scope="module")
def _one_torch_thread() -> Iterator[None]:
    # The trainer's own setting (torch_threads 1): far faster for these small ops on a shared machine.
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="module")
def sample() -> SimpleNamespace:
    return fixed_sample()


@pytest.fixture(scope="module")
def reference(sample: SimpleNamespace) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
    model, target = networks()
    loss, q_taken = reference_loss(model, target, sample, DQN)
    return loss, q_taken, grads(model, loss)


def test_the_fixed_batch_is_book_flight_form_like(sample: SimpleNamespace) -> None:
    # Long calendar trees beside short forms (so the biLSTM runs in more than one bucket),
    # filled boxes (value_match), typing actions, bootstrapped and final transitions.
    lengths = [o.n_elements for o in sample.obs + sample.next_obs]
    assert max(lengths) >= 45 and min(lengths) <= 20
    assert any((o.value_field >= 0).any() for o in sample.obs)
    assert (sample.actions[:, 1] == 1).any() and 0 < sample.dones.sum() < len(sample.dones)


def test_td_loss_q_values_and_gradients_match_the_reference(sample, reference) -> None:
    ref_loss, ref_q, ref_grads = reference
    model, target = networks()
    loss, q_taken = qweb_td_loss(model, target, sample, DQN)
    torch.testing.assert_close(q_taken, ref_q, rtol=RTOL, atol=ATOL)
    torch.testing.assert_close(loss, ref_loss, rtol=RTOL, atol=ATOL)
    got = grads(model, loss)
    assert any(g.abs().max() > 0 for name, g in got.items() if name.startswith("lstm_backward"))
    for name, g in got.items():
        torch.testing.assert_close(g, ref_grads[name], rtol=RTOL, atol=ATOL, msg=lambda m, n=name: f"{n}: {m}")


def test_every_q_value_of_every_page_matches_the_reference(sample) -> None:
    model, _ = networks()
    pages = sample.obs + sample.next_obs
    with torch.no_grad():
        q = model(collate(pages))
        for b, o in enumerate(pages):
            ref = reference_q(model, o, {"siblings": 1.0})
            n = o.n_elements
            torch.testing.assert_close(q.q_element[b, :n], ref["element"], rtol=RTOL, atol=ATOL)
            torch.testing.assert_close(q.q_kind[b, :n], ref["kind"], rtol=RTOL, atol=ATOL)
            torch.testing.assert_close(q.q_field[b, :n, :o.n_fields], ref["field"], rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("change", [{"siblings": 0.9}, {"n_steps": 2}, {"clip": 0.5}])
def test_the_reference_tells_a_changed_rule_apart(sample, reference, change: dict) -> None:
    # The comparison above can fail: one rule changed in the reference moves the loss or the
    # gradients beyond the tolerance.
    ref_loss, _, ref_grads = reference
    model, target = networks()
    loss, _ = reference_loss(model, target, sample, DQN, **change)
    got = grads(model, loss)
    same = torch.allclose(loss, ref_loss, rtol=RTOL, atol=ATOL) and all(
        torch.allclose(got[k], ref_grads[k], rtol=RTOL, atol=ATOL) for k in got)
    assert not same


def test_one_observation_alone_or_in_a_batch_gives_the_same_q(sample) -> None:
    # Packing and bucketing depend on the other trees of the batch; the Q values may not.
    model, _ = networks()
    pages = sample.obs[:6]
    with torch.no_grad():
        together = model(collate(pages))
        for b, o in enumerate(pages):
            alone = model(collate([o]))
            n = o.n_elements
            torch.testing.assert_close(together.q_element[b, :n], alone.q_element[0, :n], rtol=RTOL, atol=ATOL)
            torch.testing.assert_close(together.q_field[b, :n], alone.q_field[0, :n], rtol=RTOL, atol=ATOL)



def test_the_q_of_one_element_per_page_is_the_full_forwards(sample) -> None:
    # The TD loss asks for one element per page (the heads and the biLSTM then read less);
    # that element's Q values are those of the whole forward pass, first and last elements too.
    model, _ = networks()
    pages = sample.obs
    batch = collate(pages)
    rows = torch.arange(len(pages))
    lengths = batch.element_valid.sum(1)
    with torch.no_grad():
        full = model(batch)
        for elements in (torch.zeros(len(pages), dtype=torch.long), lengths - 1, sample.actions[:, 0]):
            one = model(batch, elements=elements)
            for name in ("q_element", "q_kind", "q_field"):
                torch.testing.assert_close(getattr(one, name)[rows, elements], getattr(full, name)[rows, elements],
                                           rtol=RTOL, atol=ATOL)
