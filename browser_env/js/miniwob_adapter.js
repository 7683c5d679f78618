// qweb adapter for the official MiniWoB++ pages (the `miniwob` package).
//
// Injected after driver.js and before the page's own scripts. It gives an
// official page the `window.QWEB` runtime protocol of our bundled pages
// (docs/task-protocol.md) on top of the page's own `core` object:
//   - a virtual clock (Date, performance.now, timers, requestAnimationFrame)
//     that advances only through advanceClock, so slow training never runs
//     the page's timers out and a seed replays the same episode;
//   - Math.random seeded before the page's scripts; each reset re-seeds it
//     through the page's own Math.seedrandom, as the miniwob package does;
//   - reset(seed) starts an episode with core.startEpisodeReal(); the page's
//     episode timeout is kept dormant: our step limit ends long episodes;
//   - status() reads WOB_DONE_GLOBAL / WOB_RAW_REWARD_GLOBAL: the raw reward
//     has no time decay, and success means the full raw reward (1.0), as the
//     package's get_binary_reward counts it. There are no goal items.
// No code of the pages or of their core is copied here.
(function () {
  'use strict';
  if (window.QWEB || window.top !== window) return; // flight tasks nest a whole site in an iframe

  // ---------------------------------------------------------------- RNG --
  // Until the page's core defines Math.seedrandom, load-time randomness
  // (jQuery's expando, d3 ids) comes from a fixed mulberry32 stream.
  function mulberry32(seed) {
    let a = (seed >>> 0) || 0x9e3779b9;
    return function () {
      a = (a + 0x6d2b79f5) >>> 0;
      let t = a;
      t = Math.imul(t ^ (t >>> 15), t | 1);
      t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
      return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
    };
  }
  Math.random = mulberry32(0);

  function seedRandom(seed) {
    // The package calls Math.seedrandom(<python repr of the seed>), i.e. with a number.
    if (typeof Math.seedrandom === 'function') Math.seedrandom(seed);
    else Math.random = mulberry32(seed);
  }

  // ------------------------------------------------------- page faults --
  // A page's own handler that throws (text-editor's submit check reads an attribute
  // plain text lacks) would lose its reward; it ends the episode as a failure instead,
  // with the message in status().error, as a crashed reward function should.
  let fault = null;

  function pageFault(e) {
    const msg = e && e.message ? e.message : String(e);
    if (fault === null) fault = msg;
    console.error('qweb: page handler threw: ' + msg);
    const c = window.core;
    if (c && c.EP_TIMER != null && typeof c.endEpisode === 'function') c.endEpisode(-1, false, 'page error: ' + msg);
  }

  function guarded(fn) {
    return function () {
      try { return fn.apply(this, arguments); } catch (e) { pageFault(e); return undefined; }
    };
  }

  const wrappedListener = new WeakMap();
  const realAdd = EventTarget.prototype.addEventListener;
  const realRemove = EventTarget.prototype.removeEventListener;
  function wrapListener(l) {
    if (typeof l !== 'function' && !(l && typeof l.handleEvent === 'function')) return l;
    let w = wrappedListener.get(l);
    if (!w) {
      w = typeof l === 'function' ? guarded(l) : guarded(function (ev) { return l.handleEvent(ev); });
      wrappedListener.set(l, w);
    }
    return w;
  }
  EventTarget.prototype.addEventListener = function (type, l, o) { return realAdd.call(this, type, wrapListener(l), o); };
  EventTarget.prototype.removeEventListener = function (type, l, o) {
    return realRemove.call(this, type, (l && wrappedListener.get(l)) || l, o);
  };

  // -------------------------------------------------------- virtual clock --
  const RealDate = Date;
  const EPOCH_MS = RealDate.UTC(2026, 0, 15, 12, 0, 0);
  // epoch: 0 for timers made while the page loads, then the episode number.
  const clock = { now: 0, timers: [], nextId: 1, epoch: 0 };

  function VirtualDate(...args) {
    if (!(this instanceof VirtualDate)) return new RealDate(EPOCH_MS + clock.now).toString();
    if (args.length === 0) return new RealDate(EPOCH_MS + clock.now);
    return new RealDate(...args);
  }
  VirtualDate.prototype = RealDate.prototype;
  VirtualDate.now = function () { return EPOCH_MS + clock.now; };
  VirtualDate.UTC = RealDate.UTC;
  VirtualDate.parse = RealDate.parse;
  window.Date = VirtualDate;
  if (window.performance) window.performance.now = function () { return clock.now; };

  function addTimer(fn, delay, repeat, args) {
    const id = clock.nextId++;
    const ms = Math.max(0, Number(delay) || 0);
    clock.timers.push({ id: id, at: clock.now + ms, every: repeat ? Math.max(1, ms) : 0, fn: fn, args: args,
      epoch: clock.epoch, dormant: false });
    return id;
  }
  function clearTimer(id) { clock.timers = clock.timers.filter(function (t) { return t.id !== id; }); }
  window.setTimeout = function (fn, delay, ...args) { return addTimer(fn, delay, false, args); };
  window.setInterval = function (fn, delay, ...args) { return addTimer(fn, delay, true, args); };
  window.clearTimeout = clearTimer;
  window.clearInterval = clearTimer;
  window.requestAnimationFrame = function (fn) { return addTimer(function () { fn(clock.now); }, 16, false, []); };
  window.cancelAnimationFrame = clearTimer;

  function nextDue(end) {
    let due = null;
    for (const t of clock.timers) {
      if (t.dormant || t.at > end) continue;
      if (due === null || t.at < due.at || (t.at === due.at && t.id < due.id)) due = t;
    }
    return due;
  }

  function advanceClock(ms) {
    const end = clock.now + Math.max(0, ms);
    // Run due timers in time order; a timer may schedule more timers.
    for (let guard = 0; guard < 10000; guard++) {
      const due = nextDue(end);
      if (due === null) break;
      clock.now = Math.max(clock.now, due.at);
      if (due.every) due.at += due.every; else clearTimer(due.id);
      try {
        if (typeof due.fn === 'function') due.fn(...due.args);
        else if (typeof due.fn === 'string') (0, eval)(due.fn); // setTimeout('code', ms), as browsers allow
      } catch (e) { pageFault(e); } // a throwing timer does not stop the others, as in a browser
    }
    clock.now = end;
  }

  // Load-time one-shot timers (jQuery's ready handlers, deferred setup) run
  // before the first episode; cap how far ahead they may lie.
  const LOAD_FLUSH_MS = 2000;
  // Work the last episode left pending (animations, delayed reveals, its
  // own intervals) runs out for at most this long before the next one starts.
  const SETTLE_MS = 3000;
  let loaded = false;

  /** Advance while a timer of the given kind is due within `horizon` ms of now. */
  function drain(pending, horizon) {
    const limit = clock.now + horizon;
    for (let guard = 0; guard < 2000; guard++) {
      let at = Infinity;
      for (const t of clock.timers) if (!t.dormant && pending(t) && t.at < at) at = t.at;
      if (at > limit) break;
      advanceClock(Math.max(0, at - clock.now));
    }
  }

  /**
   * Every episode starts at virtual time 0, quiescent: pending one-shot work runs out
   * first (stopping it behind a library's back would leave jQuery or d3 believing an
   * animation frame is still queued), and intervals restart in phase.
   */
  function rewindClock() {
    if (!loaded) drain(function (t) { return !t.every; }, LOAD_FLUSH_MS);
    else drain(function (t) { return !t.every || t.epoch > 0; }, SETTLE_MS);
    loaded = true;
    for (const t of clock.timers) t.at = t.every ? t.every : Math.max(0, t.at - clock.now);
    clock.now = 0;
  }

  // ------------------------------------------------------- page state --
  // What a reload would restore but core.startEpisodeReal() does not: pages that
  // keep static controls across episodes keep typed text, ticks and scroll.
  const initialValue = new WeakMap();
  const preloaded = [];
  const IMAGE_URL = /url\(\s*["']?([^"')]+\.(?:png|jpe?g|gif|svg|webp))["']?\s*\)/gi;

  document.addEventListener('DOMContentLoaded', function () {
    for (const el of document.querySelectorAll('input, textarea')) initialValue.set(el, el.getAttribute('value'));
    // Images named only in CSS (`content: url(...)` icons) load when first shown, so the
    // first episode would lay them out at width 0; fetching them now, before the load
    // event, makes every episode see them loaded.
    for (const sheet of document.styleSheets) {
      let rules = [];
      try { rules = sheet.cssRules || []; } catch (e) { continue; }
      for (const rule of rules) {
        for (const m of rule.cssText.matchAll(IMAGE_URL)) {
          const img = new Image();
          img.src = new URL(m[1], sheet.href || location.href).href;
          preloaded.push(img);
        }
      }
    }
  });

  function changed(el) {
    if (el.tagName === 'SELECT') return Array.from(el.options).some(function (o) { return o.selected !== o.defaultSelected; });
    if (el.type === 'checkbox' || el.type === 'radio') return el.checked !== el.defaultChecked;
    return el.value !== el.defaultValue;
  }

  /**
   * The form reset algorithm, the only way to make a control "clean" again: a control
   * whose value was set keeps ignoring later `value` attribute or text changes.
   */
  function resetControls(els) {
    const forms = new Set();
    const tmp = document.createElement('form');
    for (const el of els) {
      if (el.form) { forms.add(el.form); continue; }
      const parent = el.parentNode;
      const next = el.nextSibling;
      tmp.appendChild(el);
      tmp.reset();
      parent.insertBefore(el, next);
    }
    for (const f of forms) f.reset();
  }

  function restorePageState() {
    const dirty = [];
    for (const el of document.querySelectorAll('input, textarea, select')) {
      if (initialValue.has(el)) {
        // Our driver may have typed into a checkbox, which writes its value attribute.
        const v = initialValue.get(el);
        if (el.getAttribute('value') !== v) { if (v === null) el.removeAttribute('value'); else el.setAttribute('value', v); }
      }
      if (changed(el) && el.parentNode) dirty.push(el);
    }
    resetControls(dirty);
    for (const el of document.querySelectorAll('*')) {
      if (el.scrollTop) el.scrollTop = 0;
      if (el.scrollLeft) el.scrollLeft = 0;
    }
    window.scrollTo(0, 0);
    if (document.activeElement && document.activeElement.blur) document.activeElement.blur();
    const sel = window.getSelection && window.getSelection();
    if (sel) sel.removeAllRanges();
  }

  // ------------------------------------------------------------ episode --
  const ep = { seed: 0, utterance: '', started: false };

  function core() {
    if (typeof window.core !== 'object' || typeof window.core.startEpisodeReal !== 'function') {
      throw new Error('page has no MiniWoB core (core.startEpisodeReal missing)');
    }
    return window.core;
  }

  /** The page's episode timeout stays scheduled (endEpisode needs its id) but never fires. */
  function silenceEpisodeTimer(c) {
    for (const t of clock.timers) if (t.id === c.EP_TIMER) t.dormant = true;
  }

  function rawReward() { return Number(window.WOB_RAW_REWARD_GLOBAL) || 0; }

  const QWEB = {
    version: 1,
    source: 'miniwob',
    advanceClock: advanceClock,

    /** Start episode `seed` through the page's own core, without reloading the page. */
    reset: function (seed, options) {
      options = options || {};
      if (Array.isArray(options.goal_subset)) throw new Error('official MiniWoB++ tasks have no goal items (goal_subset)');
      const c = core();
      rewindClock();
      clock.epoch += 1;
      if (c.cover_div == null) c.startEpisode(); // the page's onload normally does this
      restorePageState();
      fault = null;
      ep.seed = seed >>> 0;
      seedRandom(ep.seed);
      if (typeof c.setDataMode === 'function') c.setDataMode(String(options.data_mode || 'train'));
      c.startEpisodeReal();
      silenceEpisodeTimer(c);
      advanceClock(0); // zero-delay work scheduled by genProblem
      ep.utterance = typeof c.getUtterance === 'function' ? c.getUtterance() : '';
      ep.started = true;
      return QWEB.describe();
    },

    /** The instruction; its fields come from the package's extractor on the Python side. */
    describe: function () {
      return { fields: [], utterance: ep.utterance, goal: [], goal_subset: null };
    },

    status: function () {
      const done = ep.started && Boolean(window.WOB_DONE_GLOBAL);
      const raw = rawReward();
      return {
        done: done, success: done && raw >= 1 - 1e-9, potential: 0, satisfied: [], time_ms: clock.now,
        error: fault, raw_reward: raw, reason: window.WOB_REWARD_REASON == null ? null : String(window.WOB_REWARD_REASON),
      };
    },

    /** Official tasks ship no oracle. */
    oracleAction: function () { return null; },
  };
  window.QWEB = QWEB;
})();
