// qweb page runtime: one protocol for every bundled task page.
//
// A task page loads core/clock.js, this file, then its own task script, which
// calls `QWEB.defineTask({...})` (see docs/task-protocol.md). The runtime owns:
//   - a seeded random generator (Math.random is replaced by it),
//   - the virtual clock of core/clock.js (Date, performance.now, timers), which
//     advances only when the environment says so (QWEB.advanceClock),
//   - the episode lifecycle: reset(seed) -> instruction, finish() -> done,
//   - goal items evaluated on the live DOM (potential = satisfied / total),
//   - the oracle protocol (next action towards a goal item).
(function () {
  'use strict';

  // ---------------------------------------------------------------- RNG --
  function makeRng(seed) {
    // mulberry32: small, fast, and identical in every JS engine.
    let a = (seed >>> 0) || 0x9e3779b9;
    const next = function () {
      a = (a + 0x6d2b79f5) >>> 0;
      let t = a;
      t = Math.imul(t ^ (t >>> 15), t | 1);
      t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
      return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
    };
    next.int = function (lo, hi) { return lo + Math.floor(next() * (hi - lo)); };
    next.choice = function (xs) { return xs[Math.floor(next() * xs.length)]; };
    next.shuffle = function (xs) {
      const out = xs.slice();
      for (let i = out.length - 1; i > 0; i--) {
        const j = Math.floor(next() * (i + 1));
        const tmp = out[i]; out[i] = out[j]; out[j] = tmp;
      }
      return out;
    };
    next.sample = function (xs, k) { return next.shuffle(xs).slice(0, k); };
    return next;
  }

  // -------------------------------------------------------- virtual clock --
  // One clock for every qweb page (core/clock.js, loaded before this file).
  if (!window.__qwebClock) throw new Error('qweb runtime: load core/clock.js before core/runtime.js');
  const clock = window.__qwebClock.install();

  // ------------------------------------------------------------ episode --
  let task = null;
  const ep = {
    seed: 0, fields: [], utterance: '', goal: [], done: false, success: false,
    subset: null, subsetEnd: false, error: null,
  };

  // Remember clicks so "this element was clicked" is a goal item visible in
  // the DOM (data-qweb-clicked), which the potential and snapshots can read.
  // A click on a child (a <span> in a <button>) counts for its ancestors too.
  document.addEventListener('click', function (ev) {
    if (ep.done) return;
    const area = document.getElementById('area');
    for (let el = ev.target; el && el.setAttribute && el !== area; el = el.parentElement) {
      el.setAttribute('data-qweb-clicked', 'true');
    }
  }, true);

  function fieldValue(key) {
    for (const kv of ep.fields) if (kv[0] === key) return kv[1];
    throw new Error('instruction has no field ' + JSON.stringify(key));
  }

  function normalise(s) { return String(s == null ? '' : s).replace(/\s+/g, ' ').trim(); }

  function checkItem(item) {
    const el = typeof item.selector === 'string' ? document.querySelector(item.selector) : null;
    if (!el) return false;
    switch (item.check) {
      case 'clicked': return el.getAttribute('data-qweb-clicked') === 'true';
      case 'value': {
        // equals may list several accepted values (e.g. an airport's menu label or its name).
        const want = Array.isArray(item.equals) ? item.equals : [item.equals];
        const have = normalise(el.value);
        return want.some(function (w) { return have === normalise(w); });
      }
      case 'checked': return Boolean(el.checked) === Boolean(item.equals);
      case 'selected': return Boolean(el.selected) === Boolean(item.equals);
      case 'text': return normalise(el.textContent) === normalise(item.equals);
      case 'class': return el.classList.contains(item.equals);
      case 'attr': return el.getAttribute(item.name) === item.equals;
      default: throw new Error('unknown goal check ' + JSON.stringify(item.check));
    }
  }

  function activeItems() {
    const all = ep.goal.map(function (_, i) { return i; });
    return ep.subset === null ? all : ep.subset;
  }

  function goalStatus() {
    const items = activeItems();
    const ok = items.map(function (i) { return checkItem(ep.goal[i]); });
    const n = ok.filter(Boolean).length;
    return { satisfied: ok, potential: items.length ? n / items.length : 0, all: n === items.length };
  }

  function status() {
    const g = goalStatus();
    // Goal simulation: reaching the sub-goal ends the episode as a success, unless the
    // sub-goal includes the page's own end (its submit): then the page ends it (finish).
    if (!ep.done && ep.subset !== null && !ep.subsetEnd && g.all) { ep.done = true; ep.success = true; }
    return { done: ep.done, success: ep.success, potential: g.potential, satisfied: g.satisfied, time_ms: clock.now(), error: ep.error };
  }

  const QWEB = {
    version: 1,
    makeRng: makeRng,
    advanceClock: clock.advance,
    normalise: normalise,
    fieldValue: fieldValue,

    /** Register the page's task; called once by the task script. */
    defineTask: function (spec) {
      for (const key of ['setup', 'oracleStep']) {
        if (typeof spec[key] !== 'function') throw new Error('task is missing ' + key + '()');
      }
      task = spec;
    },

    /** The area element tasks render into (cleared on every reset). */
    area: function () { return document.getElementById('area'); },

    /** End the episode; success means every active goal item holds now. */
    finish: function () {
      if (ep.done) return;
      ep.success = goalStatus().all;
      ep.done = true;
    },

    /** Start an episode from a seed without reloading the page. */
    reset: function (seed, options) {
      if (task === null) throw new Error('page defined no task (QWEB.defineTask was never called)');
      options = options || {};
      clock.reset();
      ep.seed = seed >>> 0; ep.done = false; ep.success = false; ep.error = null; ep.subset = null; ep.subsetEnd = false;
      const rng = makeRng(ep.seed);
      Math.random = rng;
      // User forms (task.keepPage) are reloaded per episode and never cleared here.
      const area = QWEB.area() || document.body;
      if (!task.keepPage) {
        area.innerHTML = '';
        area.className = '';
        area.removeAttribute('style');
      }
      if (document.activeElement && document.activeElement.blur) document.activeElement.blur();
      const instr = task.setup(rng, area, options) || {};
      ep.fields = (instr.fields || []).map(function (kv) { return [String(kv[0]), String(kv[1])]; });
      ep.utterance = String(instr.utterance || '');
      ep.goal = (task.goal ? task.goal() : []).map(function (g) { return Object.assign({}, g); });
      const query = document.getElementById('query');
      if (query) query.textContent = ep.utterance;
      if (Array.isArray(options.goal_subset)) {
        for (const i of options.goal_subset) {
          if (!(i >= 0 && i < ep.goal.length)) throw new Error('goal_subset index ' + i + ' out of range');
        }
        // A sub-goal is work still to do: items that already hold are dropped, and a
        // sub-goal with nothing left falls back to the whole goal. With goal_subset_end
        // the sub-goal also takes the page's own end (its submit), which ends the episode
        // (success when the items hold); that alone is a sub-goal too ("just submit").
        ep.subsetEnd = Boolean(options.goal_subset_end);
        ep.subset = options.goal_subset.filter(function (i) { return !checkItem(ep.goal[i]); });
        if (ep.subset.length === 0 && !ep.subsetEnd) ep.subset = null;
      }
      return QWEB.describe();
    },

    /** The instruction and goal of the current episode, as plain data. */
    describe: function () {
      return {
        fields: ep.fields.map(function (kv) { return kv.slice(); }),
        utterance: ep.utterance,
        goal: ep.goal.map(function (g) {
          return { selector: g.selector, check: g.check, equals: g.equals === undefined ? null : g.equals,
            name: g.name || null, terminal: Boolean(g.terminal), field: g.field === undefined ? null : g.field };
        }),
        goal_subset: ep.subset,
      };
    },

    status: status,

    /**
     * The oracle's next action, or null when nothing is left to do.
     * `items` restricts it to some goal items; `finish` adds the task's
     * closing action (a submit click) once those items hold.
     * Returns {kind: 'click'|'type', element, field?}.
     */
    oracleAction: function (items, finish) {
      if (ep.done) return null;
      const which = items == null ? activeItems() : items;
      for (const i of which) {
        if (checkItem(ep.goal[i])) continue;
        const a = task.oracleStep(i, ep.goal[i]);
        if (a) return a;
      }
      if (finish !== false && task.oracleFinish) return task.oracleFinish() || null;
      return null;
    },
  };
  window.QWEB = QWEB;
})();
