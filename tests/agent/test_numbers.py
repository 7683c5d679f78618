"""agent.numbers: month names read with their numbers, and each element's number ranked in its group."""

from __future__ import annotations

import dataclasses

import torch
from qweb_obs import element, observation

from agent import QWebConfig, Vocabulary, collate, encode_observation
from agent.encoding import ATTRIBUTES, N_FLAGS, flag_count
from agent.numbers import kind_and_value, number_of, number_ranks, superlative_records, with_month_numbers
from agent.qweb import QWeb

CONFIG = QWebConfig(vocab_size=1000, shallow=True, value_match=True)


def results_page(criterion: str = "cheapest") -> dict:
    # official book-flight's results: per flight a duration div and a "Book flight for $N" button
    els = [element(0, tag="div", leaf=0, id="results")]
    for i, (duration, price) in enumerate((("5h 23m", 372), ("2h 5m", 910), ("11h 0m", 372), ("2h 5m", 415))):
        base = 1 + 3 * i
        els += [element(base, 0, 1, tag="div", leaf=0, class_="flight"),
                element(base + 1, base, 2, tag="div", text=duration, class_="time-duration"),
                element(base + 2, base, 2, tag="button", text=f"Book flight for ${price}", class_="flight-price")]
    return observation([("criterion", criterion)], els)


def test_a_number_is_read_as_the_page_shows_it() -> None:
    assert number_of("5h 23m") == 323 and number_of("11h 0m") == 660 and number_of("2 hours 5 minutes") == 125
    assert number_of("Book flight for $1,234") == 1234 and number_of("-3.5 degrees") == -3.5
    assert number_of("3 horses") == 3 and number_of("Submit") is None


def test_ranks_are_the_least_and_greatest_of_each_tag_and_class_ties_included() -> None:
    ranks = number_ranks(list(results_page()["elements"])).tolist()
    durations, prices = [ranks[2 + 3 * i] for i in range(4)], [ranks[3 + 3 * i] for i in range(4)]
    assert durations == [[0, 0], [1, 0], [0, 1], [1, 0]]  # 2h 5m twice is the least; 11h the greatest
    assert prices == [[1, 0], [0, 1], [1, 0], [0, 0]]
    assert ranks[0] == [0, 0] and ranks[1] == [0, 0]  # no number: no rank
    one = [element(0, tag="span", text="7"), element(1, tag="span", text="7"), element(2, tag="b", text="9")]
    assert number_ranks(one).tolist() == [[0, 0]] * 3  # all the same, or alone in its group: nothing to rank


def test_number_ranks_are_two_more_flags_the_network_reads() -> None:
    ranked = dataclasses.replace(CONFIG, number_ranks=True)
    assert flag_count(ranked) == flag_count(CONFIG) + 2
    obs = results_page()
    plain, enc = (encode_observation(obs, Vocabulary(1000), c) for c in (CONFIG, ranked))
    assert torch.equal(enc.element_flags[:, :N_FLAGS], plain.element_flags)
    assert enc.element_flags[:, N_FLAGS:].tolist() == number_ranks(list(obs["elements"])).tolist()
    torch.manual_seed(0)
    net = QWeb(ranked)
    batch = collate([enc])
    before = net(batch).q_element.clone()
    flipped = enc.element_flags.clone()
    flipped[:, N_FLAGS:] = 1 - flipped[:, N_FLAGS:]
    after = net(collate([dataclasses.replace(enc, element_flags=flipped)])).q_element
    assert not torch.allclose(before, after)  # the flags reach the Q values


def test_month_numbers_let_a_calendar_header_match_a_date_written_in_numbers() -> None:
    assert with_month_numbers(["october", "2016"]) == ["october", "10", "2016"]
    assert with_month_numbers(["Dec", "25"]) == ["Dec", "12", "25"] and with_month_numbers(["monday"]) == ["monday"]
    obs = observation([("date", "10/09/2016")], [element(0, tag="div", leaf=0, class_="ui-datepicker"),
                                                 element(1, 0, 1, tag="span", text="October 2016"),
                                                 element(2, 0, 1, tag="span", text="November 2016")])
    text = ATTRIBUTES.index("text")
    for config, words in ((CONFIG, [["2016"], ["2016"]]), (dataclasses.replace(CONFIG, month_numbers=True),
                                                            [["10", "2016"], ["2016"]])):
        vocab = Vocabulary(1000)
        enc = encode_observation(obs, vocab, config)
        overlaps = {1: [], 2: []}
        for (i, _), tok in zip(enc.overlap_pos.tolist(), enc.overlap_token.tolist(), strict=True):
            overlaps[i].append(vocab.to_dict()["words"][tok])
        assert [sorted(overlaps[1]), sorted(overlaps[2])] == words, config
        assert vocab.ids(["october"], grow=False)[0] in enc.element_tokens[1, text].tolist()



def test_a_number_knows_its_kind_and_a_time_of_day_reads_as_minutes_after_midnight() -> None:
    assert kind_and_value("10:23 PM") == ("time", 22 * 60 + 23) and kind_and_value("12:05 AM") == ("time", 5)
    assert kind_and_value("Book flight for $1,234") == ("price", 1234) and kind_and_value("5h 23m") == ("duration", 323)
    assert kind_and_value("3 horses") == ("number", 3) and kind_and_value("Submit") is None


def test_a_superlative_flags_the_whole_record_of_the_number_it_asks_for() -> None:
    def flagged(criterion: str) -> list[int]:
        obs = results_page(criterion)
        enc = encode_observation(obs, Vocabulary(1000), dataclasses.replace(CONFIG, superlatives=True))
        return [i for i, row in enumerate(enc.element_flags.tolist()) if row[-1]]

    # flight i is elements 1 + 3i (its div), 2 + 3i (duration), 3 + 3i (the button that books it)
    assert flagged("cheapest") == [1, 2, 3, 7, 8, 9]  # $372 twice: both records, ties included
    assert flagged("shortest") == [4, 5, 6, 10, 11, 12]  # the button of the 2h 5m flights, not only its duration
    assert flagged("longest") == [7, 8, 9] and flagged("any") == []  # no superlative: nothing asked
    assert flag_count(dataclasses.replace(CONFIG, superlatives=True)) == flag_count(CONFIG) + 1


def test_a_superlative_skips_groups_of_another_kind_and_a_generic_one_takes_any() -> None:
    els = [element(0, tag="ul", leaf=0), element(1, 0, 1, tag="li", text="10:23 PM"), element(2, 0, 1, tag="li", text="9:05 AM"),
           element(3, tag="ol", leaf=0), element(4, 3, 1, tag="span", text="$5"), element(5, 3, 1, tag="span", text="$9")]
    parent = [-1, 0, 0, -1, 3, 3]
    assert superlative_records(els, parent, ["latest"]).tolist() == [0, 1, 0, 0, 0, 0]  # times only; 10:23 PM
    assert superlative_records(els, parent, ["earliest"]).tolist() == [0, 0, 1, 0, 0, 0]
    assert superlative_records(els, parent, ["largest"]).tolist() == [0, 1, 0, 0, 0, 1]  # any kind: each group's greatest
    assert superlative_records(els, parent, ["cheapest"]).tolist() == [0, 0, 0, 0, 1, 0]
