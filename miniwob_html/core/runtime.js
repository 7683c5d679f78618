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
// It runs before the task's (or a user form's) own scripts and keeps its own references to
// the built-ins that rewards depend on, so a page that replaces them (JSON.stringify,
// Array.prototype.map, document.querySelector, ...) cannot change what a goal item says.
(function () {
  'use strict';

  // ---------------------------------------------------------- built-ins --
  const uncurry = Function.prototype.bind.bind(Function.prototype.call);
  const assign = Object.assign;
  const stringify = JSON.stringify;
  const toStr = String;
  const isArray = Array.isArray;
  const floor = Math.floor;
  const imul = Math.imul;
  const ErrorCtor = Error;
  const slice = uncurry(Array.prototype.slice);
  const querySelector = uncurry(Document.prototype.querySelector);
  const getById = uncurry(Document.prototype.getElementById);
  const getAttr = uncurry(Element.prototype.getAttribute);
  const setAttr = uncurry(Element.prototype.setAttribute);
  const removeAttr = uncurry(Element.prototype.removeAttribute);
  const hasClass = uncurry(DOMTokenList.prototype.contains);
  const addListener = uncurry(EventTarget.prototype.addEventListener);
  const regexpReplace = uncurry(RegExp.prototype[Symbol.replace]);
  const strTrim = uncurry(String.prototype.trim);
  const RegExpProto = RegExp.prototype;
  const regexpExec = RegExpProto.exec;
  const SPACE = /\s+/g;
  // The same with the built-in exec pinned on it, for while a page has replaced
  // RegExp.prototype.exec (pinned, V8 takes a slow path; see browser_env/js/driver.js).
  const SPACE_PINNED = /\s+/g;
  Object.defineProperty(SPACE_PINNED, 'exec', { value: regexpExec });
  Object.defineProperty(SPACE_PINNED, 'flags', { value: 'g' });
  function map(xs, f) { const out = []; for (let i = 0; i < xs.length; i++) out[i] = f(xs[i], i); return out; }

  // ---------------------------------------------------------------- RNG --
  function makeRng(seed) {
    // mulberry32: small, fast, and identical in every JS engine.
    let a = (seed >>> 0) || 0x9e3779b9;
    const next = function () {
      a = (a + 0x6d2b79f5) >>> 0;
      let t = a;
      t = imul(t ^ (t >>> 15), t | 1);
      t ^= t + imul(t ^ (t >>> 7), t | 61);
      return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
    };
    next.int = function (lo, hi) { return lo + floor(next() * (hi - lo)); };
    next.choice = function (xs) { return xs[floor(next() * xs.length)]; };
    next.shuffle = function (xs) {
      const out = slice(xs);
      for (let i = out.length - 1; i > 0; i--) {
        const j = floor(next() * (i + 1));
        const tmp = out[i]; out[i] = out[j]; out[j] = tmp;
      }
      return out;
    };
    next.sample = function (xs, k) { return slice(next.shuffle(xs), 0, k); };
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
  addListener(document, 'click', function (ev) {
    if (ep.done) return;
    const area = getById(document, 'area');
    for (let el = ev.target; el && el.setAttribute && el !== area; el = el.parentElement) {
      setAttr(el, 'data-qweb-clicked', 'true');
    }
  }, true);

  function fieldValue(key) {
    for (let i = 0; i < ep.fields.length; i++) if (ep.fields[i][0] === key) return ep.fields[i][1];
    throw new ErrorCtor('instruction has no field ' + stringify(key));
  }

  function normalise(s) {
    return strTrim(regexpReplace(RegExpProto.exec === regexpExec ? SPACE : SPACE_PINNED, toStr(s == null ? '' : s), ' '));
  }

  function checkItem(item) {
    const el = typeof item.selector === 'string' ? querySelector(document, item.selector) : null;
    if (!el) return false;
    switch (item.check) {
      case 'clicked': return getAttr(el, 'data-qweb-clicked') === 'true';
      case 'value': {
        // equals may list several accepted values (e.g. an airport's menu label or its name).
        const want = isArray(item.equals) ? item.equals : [item.equals];
        const have = normalise(el.value);
        for (let i = 0; i < want.length; i++) if (have === normalise(want[i])) return true;
        return false;
      }
      case 'checked': return Boolean(el.checked) === Boolean(item.equals);
      case 'selected': return Boolean(el.selected) === Boolean(item.equals);
      case 'text': return normalise(el.textContent) === normalise(item.equals);
      case 'class': return hasClass(el.classList, item.equals);
      case 'attr': return getAttr(el, item.name) === item.equals;
      default: throw new ErrorCtor('unknown goal check ' + stringify(item.check));
    }
  }

  function activeItems() {
    return ep.subset === null ? map(ep.goal, function (_, i) { return i; }) : ep.subset;
  }

  function goalStatus() {
    const items = activeItems();
    const ok = map(items, function (i) { return checkItem(ep.goal[i]); });
    let n = 0;
    for (let i = 0; i < ok.length; i++) if (ok[i]) n++;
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
      if (typeof spec.setup !== 'function') throw new ErrorCtor('task is missing setup()');
      if (typeof spec.oracleStep !== 'function') throw new ErrorCtor('task is missing oracleStep()');
      task = spec;
    },

    /** The area element tasks render into (cleared on every reset). */
    area: function () { return getById(document, 'area'); },

    /** End the episode; success means every active goal item holds now. */
    finish: function () {
      if (ep.done) return;
      ep.success = goalStatus().all;
      ep.done = true;
    },

    /** Start an episode from a seed without reloading the page. */
    reset: function (seed, options) {
      if (task === null) throw new ErrorCtor('page defined no task (QWEB.defineTask was never called)');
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
        removeAttr(area, 'style');
      }
      if (document.activeElement && document.activeElement.blur) document.activeElement.blur();
      const instr = task.setup(rng, area, options, ep.seed) || {};   // the seed: which block a page is in
      ep.fields = map(instr.fields || [], function (kv) { return [toStr(kv[0]), toStr(kv[1])]; });
      ep.utterance = toStr(instr.utterance || '');
      ep.goal = map(task.goal ? task.goal() : [], function (g) { return assign({}, g); });
      const query = getById(document, 'query');
      if (query) query.textContent = ep.utterance;
      if (isArray(options.goal_subset)) {
        const subset = options.goal_subset;
        for (let k = 0; k < subset.length; k++) {
          const i = subset[k];
          if (!(i >= 0 && i < ep.goal.length)) throw new ErrorCtor('goal_subset index ' + i + ' out of range');
        }
        // A sub-goal is work still to do: items that already hold are dropped, and a
        // sub-goal with nothing left falls back to the whole goal. With goal_subset_end
        // the sub-goal also takes the page's own end (its submit), which ends the episode
        // (success when the items hold); that alone is a sub-goal too ("just submit").
        ep.subsetEnd = Boolean(options.goal_subset_end);
        ep.subset = [];
        for (let k = 0; k < subset.length; k++) if (!checkItem(ep.goal[subset[k]])) ep.subset[ep.subset.length] = subset[k];
        if (ep.subset.length === 0 && !ep.subsetEnd) ep.subset = null;
      }
      return QWEB.describe();
    },

    /** The instruction and goal of the current episode, as plain data. */
    describe: function () {
      return {
        fields: map(ep.fields, function (kv) { return slice(kv); }),
        utterance: ep.utterance,
        goal: map(ep.goal, function (g) {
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
      for (let k = 0; k < which.length; k++) {
        const i = which[k];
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
