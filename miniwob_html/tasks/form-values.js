// Form families, part 1: the page seed's block and the held-out rule for instruction values.
//
// The runtime hands every task's setup() the episode's page seed after its random stream;
// form-common.js gives it to QWEB_FORMS.begin before a page is made. The seed's block
// follows trainers/run/seeding.py: training [0, 1e9), validation [1e9, 2e9), test [2e9, 2^31-1).
//
// Held-out rule: every string is put in one of ten buckets by the FNV-1a 32-bit hash of its
// lower-cased text; buckets 0-6 belong to training, 7 to validation, 8-9 to test. An episode
// draws each list entry (a first name, a street word, an airport by its code, a product, ...)
// only from its block's buckets, and keeps a composed or random value (an e-mail address, a
// password, a zip code, a date) only when the whole value hashes into its block as well. So no
// value of a test episode ever appears in a training or validation episode, and none of their
// list entries either (the tests sample thousands of seeds to check it).
(function () {
  'use strict';
  const W = window.QWEB_FORM_WORDS;
  if (!W) throw new Error('form families: load ../data/form-words.js before form-values.js');
  const VALIDATION_BASE = 1000000000;
  const TEST_BASE = 2000000000;
  const BUCKETS = { training: [0, 1, 2, 3, 4, 5, 6], validation: [7], test: [8, 9] };
  const MAX_TRIES = 1000;
  let pageSeed = 0;


  function blockOf(seed) {
    if (seed < VALIDATION_BASE) return 'training';
    return seed < TEST_BASE ? 'validation' : 'test';
  }

  function bucket(text) {
    const s = String(text).toLowerCase();
    let h = 0x811c9dc5;
    for (let i = 0; i < s.length; i++) {
      h ^= s.charCodeAt(i);
      h = Math.imul(h, 0x01000193) >>> 0;
    }
    return h % 10;
  }

  function inBlock(text, block) { return BUCKETS[block].indexOf(bucket(text)) >= 0; }

  const pools = {};
  /** The entries of a list that a block may use (keyed by `key(entry)`, cached per list name). */
  function pool(name, list, block, key) {
    const id = name + ':' + block;
    if (!pools[id]) pools[id] = list.filter(function (x) { return inBlock(key ? key(x) : x, block); });
    if (pools[id].length === 0) throw new Error('form families: list ' + name + ' has no ' + block + ' entries');
    return pools[id];
  }

  /** Draw `make(rng)` until the whole value belongs to the block (deterministic in rng). */
  function keep(rng, block, make) {
    for (let i = 0; i < MAX_TRIES; i++) {
      const v = make(rng);
      if (inBlock(v, block)) return v;
    }
    throw new Error('form families: no ' + block + ' value after ' + MAX_TRIES + ' draws');
  }

  const cap = function (s) { return s.charAt(0).toUpperCase() + s.slice(1); };
  const digits = function (rng, n) { let s = ''; for (let i = 0; i < n; i++) s += rng.int(0, 10); return s; };
  const ALNUM = 'abcdefghijkmnpqrstuvwxyzABCDEFGHJKLMNPQRSTUVWXYZ23456789';
  const AIRPORTS = (window.QWEB_AIRPORTS || []).map(function (a) { return { code: a[0], city: a[1], region: a[2] }; });

  // Value makers: (rng, block) -> the instruction value.
  const make = {
    first: function (rng, b) { return rng.choice(pool('first', W.first, b)); },
    last: function (rng, b) { return rng.choice(pool('last', W.last, b)); },
    name: function (rng, b) {
      return keep(rng, b, function (r) { return cap(make.first(r, b)) + ' ' + cap(make.last(r, b)); });
    },
    username: function (rng, b) {
      return keep(rng, b, function (r) {
        const f = make.first(r, b), l = make.last(r, b);
        return r.choice([f + digits(r, 2), f + '.' + l, f.charAt(0) + l, f + '_' + l.charAt(0) + digits(r, 1), l + digits(r, 3)]);
      });
    },
    password: function (rng, b) {
      return keep(rng, b, function (r) {
        let s = '';
        const n = r.int(6, 11);
        for (let i = 0; i < n; i++) s += ALNUM.charAt(r.int(0, ALNUM.length));
        return s;
      });
    },
    email: function (rng, b) {
      return keep(rng, b, function (r) {
        const f = make.first(r, b), l = make.last(r, b);
        const local = r.choice([f + '.' + l, f + l, f.charAt(0) + '.' + l, f + digits(r, 2), l + '.' + f]);
        return local + '@' + r.choice(W.domain);
      });
    },
    street: function (rng, b) {
      return keep(rng, b, function (r) {
        return r.int(1, 2000) + ' ' + cap(r.choice(pool('street', W.street, b))) + ' ' + r.choice(W.streetType);
      });
    },
    city: function (rng, b) { return rng.choice(pool('city', AIRPORTS, b, function (a) { return a.city; })).city; },
    zip: function (rng, b) { return keep(rng, b, function (r) { return digits(r, 5); }); },
    query: function (rng, b) {
      return keep(rng, b, function (r) {
        const good = r.choice(pool('goods', W.goods, b));
        return r() < 0.6 ? r.choice(W.adjective) + ' ' + good : good;
      });
    },
    category: function (rng, b) { return rng.choice(pool('category', W.category, b)); },
    message: function (rng, b) {
      return keep(rng, b, function (r) {
        return r.choice(W.ask) + ' ' + r.choice(pool('topic', W.topic, b)) + r.choice(['.', ', thanks.', ' please.']);
      });
    },
    airport: function (rng, b) { return rng.choice(pool('airport', AIRPORTS, b, function (a) { return a.code; })); },
  };

  window.QWEB_FORMS = {
    begin: function (seed) { pageSeed = seed >>> 0; },   // each episode's setup, with the seed the runtime hands it
    seed: function () { return pageSeed; },
    block: function () { return blockOf(pageSeed); },
    blockOf: blockOf, bucket: bucket, inBlock: inBlock, pool: pool, keep: keep, make: make,
    airports: AIRPORTS, words: W, cap: cap,
  };
})();
