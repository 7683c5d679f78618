// qweb adapter for the official MiniWoB++ pages (the `miniwob` package).
//
// Injected after driver.js and miniwob_html/core/clock.js, before the page's own
// scripts. It gives an official page the `window.QWEB` runtime protocol of our
// bundled pages (docs/task-protocol.md) on top of the page's own `core` object:
//   - the shared virtual clock (core/clock.js: Date, performance.now, timers,
//     requestAnimationFrame) that advances only through advanceClock, so slow
//     training never runs the page's timers out and a seed replays the same
//     episode; each reset rewinds it to time 0 after running out pending work;
//   - Math.random seeded before the page's scripts; each reset re-seeds it
//     through the page's own Math.seedrandom, as the miniwob package does;
//   - reset(seed) starts an episode with core.startEpisodeReal(); the page's
//     episode timeout is kept dormant: our step limit ends long episodes;
//   - status() reads WOB_DONE_GLOBAL / WOB_RAW_REWARD_GLOBAL: the raw reward
//     has no time decay, and success means the full raw reward (1.0), as the
//     package's get_binary_reward counts it. There are no goal items, and the
//     potential is 0 but on the few tasks of POTENTIALS.
// No code of the pages or of their core is copied here.
(function () {
  'use strict';
  if (window.QWEB || window.top !== window) return; // flight tasks nest a whole site in an iframe
  if (!window.__qwebClock) throw new Error('qweb adapter: inject core/clock.js before miniwob_adapter.js');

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
  // The clock of every qweb page (miniwob_html/core/clock.js, injected just before this
  // file). A throwing timer is a page fault; the others still run.
  const clock = window.__qwebClock.install();
  clock.onError(pageFault);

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
  function silenceEpisodeTimer(c) { clock.makeDormant(c.EP_TIMER); }

  function rawReward() { return Number(window.WOB_RAW_REWARD_GLOBAL) || 0; }

  // ---------------------------------------------------------- potentials --
  // Official pages have no goal items, so their potential (reward augmentation, section 4.2) is 0,
  // except on the tasks below, where the page's DOM shows how much of the goal its instruction
  // states is done. Each is our own reading of the page (browser_env/official.py POTENTIAL_TASKS
  // lists the same names).
  const POTENTIALS = {
    // "Click the "Like" button on all posts by @user and then click Submit.": the share of the
    // user's buttons of that kind made active, less one for each other button made active.
    'social-media-all': function () {
      const bold = document.querySelectorAll('#query .bold');
      if (bold.length < 2) return 0;
      const kind = bold[0].textContent.trim().toLowerCase(); // Like, Reply, Retweet, Share: the buttons' classes
      const user = bold[1].textContent;
      let targets = 0, right = 0, wrong = 0;
      document.querySelectorAll('#area .media').forEach(function (post) {
        const name = post.querySelector('.username');
        const mine = name !== null && name.textContent === user;
        post.querySelectorAll('.reply, .retweet, .like, .share').forEach(function (button) {
          const want = mine && button.classList.contains(kind), on = button.classList.contains('active');
          if (want) { targets += 1; if (on) right += 1; } else if (on) wrong += 1;
        });
      });
      return targets ? (right - wrong) / targets : 0;
    },
    // "Book the cheapest one-way flight from: X to: Y on MM/DD/YYYY.": a quarter for each of the
    // From and To boxes holding an airport of the page's list that names X (Y), the date box
    // holding the date, and the results shown for that search. The booking itself is the reward.
    'book-flight': flightPotential,
    'book-flight-nodelay': flightPotential,
  };

  function flightPotential() {
    const bold = document.querySelectorAll('#query .bold');
    if (bold.length < 4) return 0;
    const airports = window.DOMESTIC_FLIGHTS || [];
    const box = function (id) { const el = document.getElementById(id); return el ? el.value : ''; };
    const names = function (value, want) { return airports.indexOf(value) !== -1 && value.indexOf(want) !== -1; };
    const done = [names(box('flight-from'), bold[1].textContent), names(box('flight-to'), bold[2].textContent),
      box('datepicker') === bold[3].textContent];
    const results = document.getElementById('results');
    const shown = results !== null && !results.classList.contains('hide') && results.querySelector('.flight') !== null;
    done.push(shown && done[0] && done[1] && done[2]);
    return done.filter(Boolean).length / done.length;
  }
  const taskName = String(location.pathname).split('/').pop().replace(/\.html$/, '');
  const potentialOf = POTENTIALS[taskName] || function () { return 0; };

  function potential() {
    try { return ep.started ? Number(potentialOf()) || 0 : 0; } catch (e) { return 0; }
  }

  const QWEB = {
    version: 1,
    source: 'miniwob',
    advanceClock: clock.advance,

    /** Start episode `seed` through the page's own core, without reloading the page. */
    reset: function (seed, options) {
      options = options || {};
      if (Array.isArray(options.goal_subset)) throw new Error('official MiniWoB++ tasks have no goal items (goal_subset)');
      const c = core();
      clock.rewind(); // time 0, quiescent, a new epoch
      if (c.cover_div == null) c.startEpisode(); // the page's onload normally does this
      restorePageState();
      fault = null;
      ep.seed = seed >>> 0;
      seedRandom(ep.seed);
      if (typeof c.setDataMode === 'function') c.setDataMode(String(options.data_mode || 'train'));
      c.startEpisodeReal();
      silenceEpisodeTimer(c);
      clock.advance(0); // zero-delay work scheduled by genProblem
      // Some pages (the -nl email tasks) return {utterance, fields}: the sentence alone is what a user reads.
      const said = typeof c.getUtterance === 'function' ? c.getUtterance() : '';
      ep.utterance = said !== null && typeof said === 'object' ? String(said.utterance || '') : String(said || '');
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
        done: done, success: done && raw >= 1 - 1e-9, potential: potential(), satisfied: [], time_ms: clock.now(),
        error: fault, raw_reward: raw, reason: window.WOB_REWARD_REASON == null ? null : String(window.WOB_REWARD_REASON),
      };
    },

    /** Official tasks ship no oracle. */
    oracleAction: function () { return null; },
  };
  window.QWEB = QWEB;
})();
