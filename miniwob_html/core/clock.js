// qweb virtual clock: the one page clock of every qweb page.
//
// Loaded before the page runtime (a `<script src="../core/clock.js">` tag in the
// bundled task pages; an init script before core/runtime.js for user forms and
// before browser_env/js/miniwob_adapter.js for the official MiniWoB++ pages).
// Loading it defines `window.__qwebClock` and changes nothing else; `install()`
// then replaces Date, performance.now, setTimeout/setInterval and
// requestAnimationFrame in this window with a clock that advances only through
// `advance(ms)`, so episodes never depend on the wall clock:
//   - Date reads a fixed epoch (2026-01-15 12:00 UTC) plus the virtual time;
//   - due timers run in time order (ties in creation order), may schedule more,
//     and may be strings of code, as browsers allow;
//   - reset() drops every timer: a page that rebuilds itself each episode;
//   - rewind() runs out pending work (animation frames 250 ms apart meanwhile)
//     and moves the timers left to time 0, in a new epoch: a page that keeps
//     its state (and its timers) across episodes;
//   - makeDormant(id) keeps a timer scheduled (its id stays valid) but never fires it;
//   - onError(fn): a throwing timer goes to fn and the other timers still run;
//     without a handler the error propagates out of advance().
// The page runtime installs it in every frame it runs in; the official-page
// adapter only in the top frame (a flight task's nested site keeps real time).
(function () {
  'use strict';
  if (window.__qwebClock) return;

  // Its own references to the built-ins it runs on: a page may replace them (the driver
  // advances this clock every step).
  const RealDate = Date;
  const max = Math.max;
  const apply = Reflect.apply;
  const indirectEval = eval;
  const EPOCH_MS = RealDate.UTC(2026, 0, 15, 12, 0, 0);
  // Runaway guards: a page whose timers keep rescheduling themselves at the same instant.
  const MAX_TIMERS_PER_ADVANCE = 10000;
  const MAX_DRAIN_ROUNDS = 2000;
  // Load-time one-shot timers (jQuery's ready handlers, deferred setup) run
  // before the first episode; cap how far ahead they may lie.
  const LOAD_FLUSH_MS = 2000;
  // Work the last episode left pending (animations, delayed reveals, its
  // own intervals) runs out for at most this long before the next one starts.
  const SETTLE_MS = 3000;
  // Animation frames come every FRAME_MS of virtual time; while rewind() runs out the last
  // episode's work, which nobody sees, every SETTLE_FRAME_MS instead. Animations driven by the
  // time they read (Raphael, jQuery, d3) end in the same state in a few frames: the official
  // click-pie's 1.5 s opening animation cost some 400 ms of Chromium per reset drawn at 16 ms.
  const FRAME_MS = 16;
  const SETTLE_FRAME_MS = 250;

  // epoch: 0 for timers made while the page loads, then one per rewind (episode).
  const clock = { now: 0, timers: [], nextId: 1, epoch: 0, rewound: false, frameMs: FRAME_MS };
  let installed = false;
  let errorHandler = null;

  function VirtualDate(...args) {
    if (!(this instanceof VirtualDate)) return new RealDate(EPOCH_MS + clock.now).toString();
    if (args.length === 0) return new RealDate(EPOCH_MS + clock.now);
    return new RealDate(...args);
  }
  VirtualDate.prototype = RealDate.prototype;
  VirtualDate.now = function () { return EPOCH_MS + clock.now; };
  VirtualDate.UTC = RealDate.UTC;
  VirtualDate.parse = RealDate.parse;

  function addTimer(fn, delay, repeat, args) {
    const id = clock.nextId++;
    const ms = max(0, Number(delay) || 0);
    clock.timers[clock.timers.length] = { id: id, at: clock.now + ms, every: repeat ? max(1, ms) : 0, fn: fn, args: args,
      epoch: clock.epoch, dormant: false };
    return id;
  }
  function clearTimer(id) {
    const kept = [];
    for (let i = 0; i < clock.timers.length; i++) if (clock.timers[i].id !== id) kept[kept.length] = clock.timers[i];
    clock.timers = kept;
  }

  function nextDue(end) {
    let due = null;
    for (let i = 0; i < clock.timers.length; i++) {
      const t = clock.timers[i];
      if (t.dormant || t.at > end) continue;
      if (due === null || t.at < due.at || (t.at === due.at && t.id < due.id)) due = t;
    }
    return due;
  }

  function fire(t) {
    if (typeof t.fn === 'function') apply(t.fn, undefined, t.args);
    else if (typeof t.fn === 'string') indirectEval(t.fn); // setTimeout('code', ms): global scope, as in a browser
  }

  /** Move time `ms` forward, running the timers that fall due on the way. */
  function advance(ms) {
    const end = clock.now + max(0, ms);
    for (let guard = 0; guard < MAX_TIMERS_PER_ADVANCE; guard++) {
      const due = nextDue(end);
      if (due === null) break;
      clock.now = max(clock.now, due.at);
      if (due.every) due.at += due.every; else clearTimer(due.id);
      try {
        fire(due);
      } catch (e) {
        if (errorHandler === null) throw e;
        errorHandler(e); // a throwing timer does not stop the others, as in a browser
      }
    }
    clock.now = end;
  }

  /**
   * Wait out the page's answer to an action: advance while a one-shot timer made since
   * `mark()` returned `since` is due within `horizon` ms of now (a debounced search, a
   * fade-in's frames). Intervals and older timers run only as time passes them.
   */
  function settle(since, horizon) {
    drain(function (t) { return !t.every && t.id >= since; }, max(0, Number(horizon) || 0));
  }

  /** Advance while a timer that `pending` selects is due within `horizon` ms of now. */
  function drain(pending, horizon) {
    const limit = clock.now + horizon;
    for (let guard = 0; guard < MAX_DRAIN_ROUNDS; guard++) {
      let at = Infinity;
      for (let i = 0; i < clock.timers.length; i++) {
        const t = clock.timers[i];
        if (!t.dormant && pending(t) && t.at < at) at = t.at;
      }
      if (at > limit) break;
      advance(max(0, at - clock.now));
    }
  }

  /**
   * Start the next episode at virtual time 0, quiescent: pending one-shot work runs out
   * first (stopping it behind a library's back would leave jQuery or d3 believing an
   * animation frame is still queued), intervals restart in phase, and timers made from
   * now on belong to the new epoch.
   */
  function rewind() {
    clock.frameMs = SETTLE_FRAME_MS;
    try {
      if (!clock.rewound) drain(function (t) { return !t.every; }, LOAD_FLUSH_MS);
      else drain(function (t) { return !t.every || t.epoch > 0; }, SETTLE_MS);
    } finally {
      clock.frameMs = FRAME_MS;
    }
    clock.rewound = true;
    for (let i = 0; i < clock.timers.length; i++) {
      const t = clock.timers[i];
      t.at = t.every ? t.every : max(0, t.at - clock.now);
    }
    clock.now = 0;
    clock.epoch += 1;
  }

  /** Time 0, no timers, ids from 1: the clock as the page found it. */
  function reset() {
    clock.now = 0; clock.timers = []; clock.nextId = 1; clock.epoch = 0; clock.rewound = false; clock.frameMs = FRAME_MS;
  }

  function makeDormant(id) {
    for (let i = 0; i < clock.timers.length; i++) if (clock.timers[i].id === id) clock.timers[i].dormant = true;
  }

  /** Replace this window's time sources with the clock (once; later calls do nothing). */
  function install() {
    if (installed) return api;
    installed = true;
    window.Date = VirtualDate;
    if (window.performance) window.performance.now = function () { return clock.now; };
    window.setTimeout = function (fn, delay, ...args) { return addTimer(fn, delay, false, args); };
    window.setInterval = function (fn, delay, ...args) { return addTimer(fn, delay, true, args); };
    window.clearTimeout = clearTimer;
    window.clearInterval = clearTimer;
    window.requestAnimationFrame = function (fn) { return addTimer(function () { fn(clock.now); }, clock.frameMs, false, []); };
    window.cancelAnimationFrame = clearTimer;
    return api;
  }

  const api = {
    version: 1,
    install: install,
    /** Virtual milliseconds since the episode started (performance.now()). */
    now: function () { return clock.now; },
    epoch: function () { return clock.epoch; },
    advance: advance,
    /** The id the next timer gets: what settle() counts from. */
    mark: function () { return clock.nextId; },
    settle: settle,
    rewind: rewind,
    reset: reset,
    makeDormant: makeDormant,
    onError: function (fn) { errorHandler = typeof fn === 'function' ? fn : null; },
  };
  window.__qwebClock = api;
})();
