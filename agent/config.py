"""QWebConfig: the hyper-parameters of QWeb and of its observation encoding (``agent.qweb``, ``agent.encoding``)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class QWebConfig:
    """Hyper-parameters of QWeb and of the observation encoding."""

    vocab_size: int = 20000
    """Rows of the word-embedding table; the Vocabulary's max_size must not exceed it."""
    embedding_dim: int = 32
    """Size of the learned word embeddings (no pretrained vectors)."""
    hidden_dim: int = 64
    """Size of field and element encodings (the biLSTM has hidden_dim // 2 per direction)."""
    min_word_count: int = 1
    """Sightings before a word gets its own embedding (1: at once); rarer words stay <unk>."""
    shallow: bool = False
    """Add the shallow encodings and their gates (equations 2 and 3)."""
    max_fields: int = 8
    """Most instruction fields; the FCs over rows of M take this many inputs."""
    attr_tokens: int = 6
    """Tokens kept per element attribute (and per attribute overlap sequence)."""
    field_tokens: int = 8
    """Tokens kept per field key and per field value."""
    kind_from_element: bool = True
    """Q(s, a_C | a_D) also reads the element encoding (False: rows of M only, as in the paper)."""
    centered_heads: bool = False
    """Centre Q(s, a_C | a_D) and Q(s, a_T | a_D) over the allowed kinds / fields (False: raw heads, as in the paper).

    The kind head is centred only on observations whose instruction has a field (see ``forward``)."""
    value_match: bool = False
    """Tell the net which field's value each element holds (False: overlap word embeddings only, as in the paper)."""
    value_match_within: bool = False
    """With value_match, an element also holds a field whose words run inside its longer value (a menu label)."""
    shallow_pairs: bool = False
    """With shallow, Q_shallow(s, a_T | a_D) per (element, field) pair (False: per field only, equation 3)."""
    acted_flag: bool = False
    """Each element also carries whether this episode's actions clicked or typed into it (False: the page only)."""
    shallow_context: int = 0
    """With shallow, Q_shallow(s, a_D) also reads this many ReLU units max-pooled over the other elements (0: off)."""
    keep_case: bool = False
    """Words keep their case: "Okay" and "okay" are two words (False: every word lower-cased)."""
    fold_matches: bool = False
    """With keep_case, word matches ignore case (shallow features, overlaps, value match); embeddings and value slots keep it."""
    join_matches: bool = False
    """Word matches also read two adjacent page words as one where joined they are an instruction word ("User name": username)."""
    value_slots: bool = False
    """A value's words are embedded as their field's slot (<value 0>, ...) in instruction and page (False: as in the paper)."""
    whole_value_slots: bool = False
    """With value_slots, page words become the slot only where all the value's words run in order ("ivan22" keeps "22")."""

    month_numbers: bool = False
    """A month's name or abbreviation reads with its number after it, in instruction and page ("October" is "october 10")."""
    number_ranks: bool = False
    """Each element also carries whether its number is the least / the greatest of its tag and class (``agent.numbers``)."""
    superlatives: bool = False
    """Each element also carries whether it lies in the record of the number asked for by "cheapest", "shortest", ..."""
    exact_text: bool = False
    """Each element also carries whether its whole text is an instruction value, punctuation kept ("in." is not "in")."""
    label_checked: bool = False
    """Each element also carries whether it is a label whose box inside is checked (a user sees the tick beside it)."""

    def __post_init__(self) -> None:
        """Reject sizes the network cannot use, before anything is built.

        The upper bounds keep a config read from a checkpoint or typed on a command line from
        allocating without bound (a vocab_size of 1e13 would be petabytes of embedding table).
        """
        limits = {"vocab_size": (2, 1_000_000), "embedding_dim": (1, 1024), "hidden_dim": (2, 2048),
                  "min_word_count": (1, 1_000_000), "max_fields": (1, 64), "attr_tokens": (1, 64),
                  "field_tokens": (1, 64), "shallow_context": (0, 1024)}
        for name, (lo, hi) in limits.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
                raise ValueError(f"{name} must be an integer within [{lo}, {hi}], not {value!r}")
        if self.hidden_dim % 2:
            raise ValueError(f"hidden_dim must be even (two LSTM directions), not {self.hidden_dim}")
        if self.vocab_size * self.embedding_dim > 2**26:
            raise ValueError(f"vocab_size * embedding_dim must be at most {2**26} (a 256 MiB table), not "
                             f"{self.vocab_size} * {self.embedding_dim}")
