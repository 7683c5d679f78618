"""The official MiniWoB++ tasks of the optional ``miniwob`` package, through our environment."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import pytest

miniwob = pytest.importorskip("miniwob")

import browser_env  # noqa: E402 - after the skip
from browser_env import official  # noqa: E402
from browser_env.tasks import UnknownTaskError, all_tasks, get_task  # noqa: E402
from trainers.evaluation.rollout import RandomPolicy  # noqa: E402

TASKS = sorted(official.official_tasks())
REPO = Path(__file__).resolve().parents[2]
STEP_CAP = 8  # one short episode per task keeps ~130 tasks near a minute


def test_every_registered_task_is_offered():
    registered = {k[len("miniwob/") : -len("-v1")] for k in gymnasium.registry if k.startswith("miniwob/")}
    assert {t.removeprefix("miniwob:") for t in TASKS} == registered
    assert len(TASKS) >= 100
    assert set(TASKS) <= set(all_tasks())


def test_pages_come_from_the_installed_package():
    root = Path(miniwob.__file__).parent / "html"
    for name in TASKS:
        spec = get_task(name)
        assert spec.root == root and (root / spec.page).is_file(), name
        assert spec.source == "miniwob" and spec.mount == "/official"
        assert spec.max_fields >= 1 and spec.max_steps >= 10
        assert spec.deterministic or spec.note, f"{name} is marked nondeterministic without a reason"


def test_no_official_page_is_copied_into_the_repository():
    skip = {".venv", ".git", "node_modules"}
    for path in REPO.rglob("*"):
        if path.suffix in (".js", ".html") and not skip & set(path.relative_to(REPO).parts):
            assert "core.startEpisodeReal = function" not in path.read_text(errors="ignore"), path


def test_gymnasium_ids_and_unknown_names():
    assert browser_env.env_id("miniwob:click-test") == "qweb/miniwob.click-test-v0"
    assert "qweb/miniwob.flight.AA-v0" in gymnasium.registry
    with pytest.raises(UnknownTaskError) as err:
        get_task("miniwob:no-such-task")
    assert "click-test" in str(err.value)


def test_fields_come_from_the_package_extractor():
    fields = get_task("miniwob:click-checkboxes").fields_from_utterance("Select ab, cd and click Submit.")
    assert fields == [("target 0", "ab"), ("target 1", "cd"), ("button", "submit")]
    assert get_task("miniwob:enter-text").fields_from_utterance("no match") == []


@pytest.fixture(scope="module")
def browser():
    # One bundled env holds the shared Chromium open, so each task's env does not relaunch it.
    keep = browser_env.make_env("click-test")
    keep.reset(seed=0)
    yield
    keep.close()


def _element(obs, tag, text=None):
    for i, e in enumerate(obs["elements"]):
        if e["tag"] == tag and (text is None or e["text"].lower() == text.lower()):
            return i
    raise AssertionError(f"no <{tag}> {text or ''} in {[(e['tag'], e['text']) for e in obs['elements']]}")


@pytest.mark.browser
@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_random_episode_starts_steps_and_ends(task, browser):
    spec = get_task(task)
    env = browser_env.make_env(task, max_steps=min(STEP_CAP, spec.max_steps))
    try:
        obs, info = env.reset(seed=5)
        start = _view(obs)
        assert obs["utterance"], "no utterance"
        assert len(obs["fields"]) <= spec.max_fields
        policy = RandomPolicy()
        policy.begin(5)
        terminated = truncated = False
        steps = 0
        while not (terminated or truncated):
            obs, reward, terminated, truncated, info = env.step(policy.act(env, obs, info))
            steps += 1
            assert steps <= STEP_CAP
        assert reward in (-1.0, 1.0)
        assert info["success"] == (reward == 1.0)
        again, _ = env.reset(seed=5)  # same page, after an episode: what leaks shows here
        if spec.deterministic:
            assert _view(again) == start, "seed 5 gave a different first observation the second time"
    finally:
        env.close()


def _view(obs):
    return obs["utterance"], obs["fields"], tuple((e["tag"], e["text"], e["value"], e["checked"]) for e in obs["elements"])


@pytest.mark.browser
def test_success_is_the_raw_reward_and_the_page_timer_never_expires(browser):
    # click-test's page gives up after 10 s; 150 steps of 100 ms is 15 s of page time.
    env = browser_env.make_env("miniwob:click-test", max_steps=200)
    try:
        obs, _ = env.reset(seed=0)
        for _ in range(150):
            obs, reward, terminated, truncated, info = env.step({"element": 0, "kind": 1, "field": 0})
            assert not (terminated or truncated)
        obs, reward, terminated, truncated, info = env.step({"element": _element(obs, "button"), "kind": 0, "field": 0})
        assert (reward, terminated, info["success"]) == (1.0, True, True)
    finally:
        env.close()


@pytest.mark.browser
def test_exact_text_flags_the_link_named_with_its_full_stop_kept(browser):
    # Validation seed 1000005053 of click-link shows the links "in" and "in." and asks for "in"; the
    # general preset's version 5 clicked "in." (results/failures/official_general5_click-link_seed0.md).
    from agent import QWebConfig, Vocabulary, encode_observation

    env = browser_env.make_env("miniwob:click-link")
    try:
        obs, _ = env.reset(seed=1000005053)
        assert [f["value"] for f in obs["fields"]] == ["in"]
        links = {e["text"]: i for i, e in enumerate(obs["elements"]) if e["text"] in ("in", "in.")}
        assert set(links) == {"in", "in."}
        config = QWebConfig(vocab_size=5000, keep_case=True, fold_matches=True, exact_text=True)
        flagged = encode_observation(obs, Vocabulary(5000), config).element_flags[:, -1]
        assert [i for i, f in enumerate(flagged.tolist()) if f] == [links["in"]]
        obs, reward, terminated, _, info = env.step({"element": links["in"], "kind": 0, "field": 0})
        assert (reward, terminated, info["success"]) == (1.0, True, True)
    finally:
        env.close()


@pytest.mark.browser
def test_label_checked_follows_the_box_inside_the_label_as_clicks_toggle_it(browser):
    # Validation seed 1000005004 of click-checkboxes: the general preset's version 5 ticked the box,
    # then clicked its label, which unticked it (results/failures/official_general5_click-checkboxes_seed0.md).
    from agent import QWebConfig, Vocabulary, encode_observation

    config = QWebConfig(vocab_size=5000, label_checked=True)
    env = browser_env.make_env("miniwob:click-checkboxes")
    try:
        obs, _ = env.reset(seed=1000005004)
        label = next(i for i, e in enumerate(obs["elements"]) if e["tag"] == "label")
        box = next(i for i, e in enumerate(obs["elements"]) if e["parent"] == obs["elements"][label]["ref"])
        ticked = []
        for target in (None, box, label):
            if target is not None:
                obs, *_ = env.step({"element": target, "kind": 0, "field": 0})
            flags = encode_observation(obs, Vocabulary(5000), config).element_flags[:, -1].tolist()
            ticked.append((bool(obs["elements"][box]["checked"]), [i for i, f in enumerate(flags) if f]))
        assert ticked == [(False, []), (True, [label]), (False, [])]
    finally:
        env.close()


@pytest.mark.browser
def test_a_wrong_answer_fails(browser):
    env = browser_env.make_env("miniwob:click-button")
    try:
        obs, _ = env.reset(seed=3)
        target = dict((f["key"], f["value"]) for f in obs["fields"])["target"]
        wrong = [i for i, e in enumerate(obs["elements"]) if e["tag"] == "button" and e["text"] != target]
        assert wrong, "seed 3 shows one button only"
        obs, reward, terminated, _, info = env.step({"element": wrong[0], "kind": 0, "field": 0})
        assert (reward, terminated, info["success"]) == (-1.0, True, False)
    finally:
        env.close()


@pytest.mark.browser
def test_a_widget_moved_out_of_the_area_is_seen_and_clickable(browser):
    # jQuery UI appends its dialog to <body>, outside #area: the observation must hold it as a user
    # sees it, below the area root, and a click on its close button must end the episode a success.
    env = browser_env.make_env("miniwob:click-dialog")
    try:
        for seed in (1, 2):
            obs, _ = env.reset(seed=seed)
            elements = obs["elements"]
            assert elements[0]["id"] == "area"
            dialog = [i for i, e in enumerate(elements) if "ui-dialog " in e["class"] + " "]
            assert len(dialog) == 1 and elements[dialog[0]]["depth"] == 1 and elements[dialog[0]]["parent"] == 0
            texts = {e["text"] for e in elements}
            assert "No search results." not in texts and "Episodes done:" not in texts  # no screen-reader or core furniture
            close = _element(obs, "button", "Close")
            obs, reward, terminated, _, info = env.step({"element": close, "kind": 0, "field": 0})
            assert (reward, terminated, info["success"]) == (1.0, True, True)
    finally:
        env.close()


def test_a_natural_language_task_reads_the_utterance_words_as_fields():
    # The package's extractor gives no field for the -nl tasks by design; the agent still needs the names.
    spec = get_task("miniwob:email-inbox-forward-nl")
    fields = spec.fields_from_utterance("Send Jaime the email from Kellia.")
    assert fields == [("word 1", "Send"), ("word 2", "Jaime"), ("word 3", "the"), ("word 4", "email"),
                      ("word 5", "from"), ("word 6", "Kellia")]
    assert spec.max_fields == 8 and spec.max_steps == get_task("miniwob:email-inbox").max_steps
    assert len(spec.fields_from_utterance(" ".join(["w"] * 20))) == 8
    # too long for the general network's 8 fields: the function words go first, then "to", "by", ...
    long = "Search for an email written by Shayne and send that email to Natalee."
    assert [v for _, v in spec.fields_from_utterance(long)] == ["Search", "email", "written", "Shayne", "send",
                                                                "email", "Natalee"]
    mine = "I need you to Mark all the emails from or by Sharai and mark them as important."
    assert [v for _, v in spec.fields_from_utterance(mine)] == ["Mark", "all", "emails", "Sharai", "mark", "important"]


@pytest.mark.browser
def test_a_page_whose_utterance_is_an_object_gives_its_sentence_only(browser):
    env = browser_env.make_env("miniwob:email-inbox-forward-nl")
    try:
        obs, _ = env.reset(seed=5)
        assert isinstance(obs["utterance"], str) and obs["utterance"].endswith(".")  # not the page's {utterance, fields}
        assert env.observation_space["utterance"].contains(obs["utterance"])
        words, said = [f["value"] for f in obs["fields"]], iter(obs["utterance"].replace(".", "").split())
        assert words and all(w in said for w in words)  # the utterance's words in order (function words may go)
    finally:
        env.close()


def _us_date_as_iso(text: str) -> str:
    month, day, year = text.split("/")
    return f"{year}-{month}-{day}"


@pytest.mark.browser
@pytest.mark.parametrize(("task", "kept"), [("enter-date", _us_date_as_iso), ("enter-time", None)])
def test_typing_a_date_or_time_into_its_box_fills_it_as_its_segments_do(browser, task, kept):
    # enter-date's box is an <input type="date"> (yyyy-mm-dd), enter-time's an <input type="time">
    # (HH:MM, asked for as "8:04PM"): a partial or other value never sticks, so typing the text
    # into `value` left each box empty and every episode failed.
    env = browser_env.make_env(f"miniwob:{task}")
    try:
        obs, _ = env.reset(seed=4)
        fields = [f["key"] for f in obs["fields"]]
        target = dict((f["key"], f["value"]) for f in obs["fields"])["target"]
        box = _element(obs, "input")
        obs, reward, terminated, _, _ = env.step({"element": box, "kind": 1, "field": fields.index("target")})
        value = obs["elements"][box]["value"]
        assert (value == kept(target) if kept else value) and not terminated
        obs, reward, terminated, _, info = env.step({"element": _element(obs, "button", "Submit"), "kind": 0, "field": 0})
        assert (reward, terminated, info["success"]) == (1.0, True, True)
    finally:
        env.close()


@pytest.mark.browser
def test_social_media_all_reports_the_share_of_its_goal_done_as_its_potential(browser):
    # Official pages have no goal items (potential 0: reward augmentation would add nothing);
    # on social-media-all the adapter reads the goal the instruction states from the page.
    env = browser_env.make_env("miniwob:social-media-all")
    try:
        obs, info = env.reset(seed=4)
        fields = {f["key"]: f["value"] for f in obs["fields"]}
        els = obs["elements"]
        index = {e["ref"]: i for i, e in enumerate(els)}

        def post_user(i):  # the username shown in the post that holds element i
            post = els[index[els[index[els[i]["parent"]]]["parent"]]]["ref"]
            return next(e["text"] for e in els if e["class"] == "username" and els[index[e["parent"]]]["parent"] == post)

        kind = fields["button"].lower()
        targets = [i for i, e in enumerate(els) if e["class"] == kind and post_user(i) == fields["user"]]
        wrong = next(i for i, e in enumerate(els) if e["class"] in {"reply", "retweet", "like", "share"} - {kind})
        assert info["potential"] == 0 and len(targets) >= 2
        obs, _, _, _, info = env.step({"element": targets[0], "kind": 0, "field": 0})
        assert info["potential"] == pytest.approx(1 / len(targets))
        obs, _, _, _, info = env.step({"element": wrong, "kind": 0, "field": 0})
        assert info["potential"] == pytest.approx(0)
        assert get_task("miniwob:social-media-all").potential and not get_task("miniwob:click-button").potential
    finally:
        env.close()


@pytest.mark.browser
def test_book_flight_is_bookable_within_its_steps_and_reports_its_potential(browser):
    # The airport menu is on the page the typing step returns (the env waits out the page's 300 ms
    # debounce, official.SETTLE_TASKS), and each quarter of the goal raises the potential: From, To,
    # the date picked on the calendar, the results of that search; the right flight is the reward.
    import re

    from agent import QWebConfig, Vocabulary, encode_observation
    from agent.numbers import number_ranks

    env = browser_env.make_env("miniwob:book-flight")
    months = ["January", "February", "March", "April", "May", "June", "July", "August", "September", "October",
              "November", "December"]
    try:
        obs, info = env.reset(seed=3)
        keys = [f["key"] for f in obs["fields"]]
        want = {f["key"]: f["value"] for f in obs["fields"]}
        seen = [info["potential"]]

        def act(pred, kind=0, field=0):
            nonlocal obs
            i = next(i for i, e in enumerate(obs["elements"]) if e["visible"] and pred(e))
            obs, reward, terminated, _, info = env.step({"element": i, "kind": kind, "field": field})
            seen.append(info["potential"])
            return reward, terminated, info

        for key, box in (("from", "flight-from"), ("to", "flight-to")):
            act(lambda e, box=box: e["id"] == box, 1, keys.index(key))
            act(lambda e, key=key: e["class"] == "ui-menu-item-wrapper" and want[key] in e["text"])
        act(lambda e: e["id"] == "datepicker")
        month, day, _ = (int(x) for x in want["date"].split("/"))
        for _ in range(3):
            shown = months.index(next(e["text"] for e in obs["elements"] if e["class"] == "ui-datepicker-month")) + 1
            if shown == month:
                break
            act(lambda e, shown=shown: e["text"] == ("Prev" if shown > month else "Next"))
        act(lambda e: e["tag"] == "a" and e["text"] == str(day))
        act(lambda e: e["id"] == "search")
        flights = [(int(re.sub(r"\D", "", e["text"])), i) for i, e in enumerate(obs["elements"])
                   if e["class"].startswith("flight-price")]
        minutes = [int(h) * 60 + int(m) for h, m in (re.findall(r"\d+", e["text"]) for e in obs["elements"]
                                                     if e["class"] == "time-duration")]
        best = (min(flights) if want["criterion"] == "cheapest" else flights[minutes.index(min(minutes))])[1]
        # model.number_ranks: the least price and the least duration carry the "least" flag, as the page shows them
        ranks = number_ranks(list(obs["elements"]))
        durations = [i for i, e in enumerate(obs["elements"]) if e["class"] == "time-duration"]
        assert {i for _, i in flights if ranks[i][0]} == {i for p, i in flights if p == min(flights)[0]}
        assert {i for i in durations if ranks[i][0]} == {durations[k] for k, m in enumerate(minutes) if m == min(minutes)}
        # model.superlatives: the instruction's "cheapest" or "shortest" flags the wanted flight's own button
        enc = encode_observation(obs, Vocabulary(5000), QWebConfig(vocab_size=5000, superlatives=True))
        asked = {i for _, i in flights if enc.element_flags[i, -1]}
        wanted = {i for p, i in flights if p == min(flights)[0]} if want["criterion"] == "cheapest" else {
            flights[k][1] for k, m in enumerate(minutes) if m == min(minutes)}
        assert asked == wanted and best in asked
        reward, terminated, info = act(lambda e: e is obs["elements"][best])
        assert (reward, terminated, info["success"]) == (1.0, True, True)
        assert len(seen) <= env.unwrapped.max_steps + 1
        assert [p for i, p in enumerate(seen) if i == 0 or p != seen[i - 1]] == [0.0, 0.25, 0.5, 0.75, 1.0]
        assert get_task("miniwob:book-flight").settle_ms > 0 and get_task("miniwob:book-flight-nodelay").settle_ms == 0
    finally:
        env.close()
