// qweb driver: injected into every page before its own scripts run.
//
// One call per environment step: perform the action, advance the page clock,
// read the task status and extract the element tree. Element refs are small
// integers, stable for the life of an episode (reset clears them).
//
// The driver is this file with its parts (navigation.js, extract.js, actions.js, snapshot.js)
// put in at their `@include` lines, all in one function scope, and the element facts of
// browser_env/elements.py passed in as ELEMENTS: browser_env.browser.driver_script builds it.
//
// A page may replace any global it likes (JSON.stringify, Array.prototype.push,
// document.querySelector, ...), before or after the driver runs. The driver therefore
// takes its own references to every built-in function it calls while it runs first,
// and calls only those; `__qweb` itself cannot be replaced. What it reads through DOM
// attributes (tagName, value, children) is the page's DOM as the page presents it.
(function (ELEMENTS) {
  'use strict';
  if (window.__qweb) return;

  // ------------------------------------------------------------- built-ins --
  const bind = Function.prototype.bind;
  const uncurry = bind.bind(Function.prototype.call); // f -> (self, ...args) => f.call(self, ...args)
  const apply = Reflect.apply;
  const defineProperty = Object.defineProperty;
  const getOwnPropertyDescriptor = Object.getOwnPropertyDescriptor;
  const freeze = Object.freeze;
  const assign = Object.assign;
  const create = Object.create;
  const keys = Object.keys;
  const hasOwn = uncurry(Object.prototype.hasOwnProperty);
  const isPrototypeOf = uncurry(Object.prototype.isPrototypeOf);
  const isArray = Array.isArray;
  const stringify = JSON.stringify;
  const parse = JSON.parse;
  const toStr = String;
  const round = Math.round;
  const ObjectProto = Object.prototype;
  const ArrayProto = Array.prototype;
  const ErrorCtor = Error;
  const URLCtor = URL;
  const urlHref = uncurry(getOwnPropertyDescriptor(URL.prototype, 'href').get);
  const WeakMapCtor = WeakMap;
  const weakMapGet = uncurry(WeakMap.prototype.get);
  const weakMapSet = uncurry(WeakMap.prototype.set);
  const MapCtor = Map;
  const mapGet = uncurry(Map.prototype.get);
  const mapSet = uncurry(Map.prototype.set);
  const WeakSetCtor = WeakSet;
  const weakSetHas = uncurry(WeakSet.prototype.has);
  const weakSetAdd = uncurry(WeakSet.prototype.add);
  const regexpReplace = uncurry(RegExp.prototype[Symbol.replace]);
  const regexpExec = RegExp.prototype.exec;
  const strTrim = uncurry(String.prototype.trim);
  const strSlice = uncurry(String.prototype.slice);
  const strIndexOf = uncurry(String.prototype.indexOf);
  const strLower = uncurry(String.prototype.toLowerCase);
  const strCharCode = uncurry(String.prototype.charCodeAt);
  const addListener = uncurry(EventTarget.prototype.addEventListener);
  const dispatch = uncurry(EventTarget.prototype.dispatchEvent);
  const preventDefault = uncurry(Event.prototype.preventDefault);
  const getById = uncurry(Document.prototype.getElementById);
  const querySelector = uncurry(Document.prototype.querySelector);
  const getRect = uncurry(Element.prototype.getBoundingClientRect);
  const getAttr = uncurry(Element.prototype.getAttribute);
  const setAttr = uncurry(Element.prototype.setAttribute);
  const removeAttr = uncurry(Element.prototype.removeAttribute);
  const closest = uncurry(Element.prototype.closest);
  // The <label>s of each kind of labelable control that takes a value (extract.js's accessible names).
  const LABELS_OF = { __proto__: null };
  for (const [tag, ctor] of [['INPUT', HTMLInputElement], ['SELECT', HTMLSelectElement], ['TEXTAREA', HTMLTextAreaElement]]) {
    LABELS_OF[tag] = uncurry(getOwnPropertyDescriptor(ctor.prototype, 'labels').get);
  }
  const checkVisibility = Element.prototype.checkVisibility ? uncurry(Element.prototype.checkVisibility) : null;
  const HTMLElementProto = HTMLElement.prototype;
  const htmlFocus = uncurry(HTMLElement.prototype.focus);
  const htmlClick = uncurry(HTMLElement.prototype.click);
  const formSubmit = HTMLFormElement.prototype.submit;
  const EventCtor = Event;
  const MouseEventCtor = MouseEvent;
  const PointerEventCtor = PointerEvent;
  const KeyboardEventCtor = KeyboardEvent;
  const InputEventCtor = InputEvent;

  // A regexp's replace looks `exec` up on the regexp. Pinning the built-in on the instance
  // makes V8 take its slow path (15 times slower), so the pinned one serves only calls made
  // while a page has replaced RegExp.prototype.exec (call() checks, one compare).
  const RegExpProto = RegExp.prototype;
  const SPACE = /\s+/g;
  const SPACE_PINNED = /\s+/g;
  defineProperty(SPACE_PINNED, 'exec', { value: regexpExec });
  defineProperty(SPACE_PINNED, 'flags', { value: 'g' });
  let space = SPACE;

  function lookup(words) {
    const set = { __proto__: null };
    for (let i = 0; i < words.length; i++) set[words[i]] = true;
    return set;
  }

  // ------------------------------------------------------------- episode --
  let refOf = new WeakMapCtor();
  let byRef = new MapCtor();
  let nextRef = 0;
  let acted = new WeakSetCtor(); // elements this episode's steps clicked or typed into, changing the page
  let lastPage = null; // the last extracted tree as text, acted marks left out
  let episodes = 0; // resets of this document
  let loadNavigation = null; // what the page did to leave before its first episode

  function resetRefs() {
    refOf = new WeakMapCtor(); byRef = new MapCtor(); nextRef = 0; navigating = null; acted = new WeakSetCtor();
  }

  // @include navigation.js

  // @include extract.js

  // @include actions.js

  /** The page runtime's status, copied into plain data of the expected types. */
  function taskStatus() {
    if (!window.QWEB) return { done: false, success: false, potential: 0, satisfied: [], time_ms: 0, error: 'page has no qweb runtime' };
    const s = window.QWEB.status();
    const held = s.satisfied;
    const satisfied = [];
    if (isArray(held)) for (let i = 0; i < held.length; i++) satisfied[i] = Boolean(held[i]);
    return {
      done: Boolean(s.done), success: Boolean(s.success), potential: +s.potential || 0, satisfied: satisfied,
      time_ms: +s.time_ms || 0, error: s.error == null ? null : toStr(s.error),
    };
  }

  // The environment's calls answer with the tree as rows (extract.js's extractRows): `dom` is
  // {rows, acted, dropped, hidden, total, cap}. The api's functions of the same names answer
  // with element dicts instead (`readable`), for tools that read them.
  function observeRows(opts) {
    const dom = extractRows(opts);
    lastPage = json(dom.rows); // the tree as text, acted marks (kept apart) left out
    return { status: taskStatus(), dom: dom };
  }

  function readable(answer) {
    const dom = answer.dom;
    if (dom === undefined) return answer;
    const elements = elementDicts(dom);
    answer.dom = { elements: elements, dropped: dom.dropped, hidden: dom.hidden, total: dom.total, cap: dom.cap };
    return answer;
  }

  function refreshMeta() {
    const m = querySelector(document, 'meta[http-equiv="refresh" i]');
    return m ? '<meta http-equiv="refresh" content="' + (getAttr(m, 'content') || '') + '">' : null;
  }

  function resetRows(seed, options, opts) {
    if (!window.QWEB) throw new ErrorCtor('page has no qweb runtime (window.QWEB missing)');
    if (episodes++ === 0) {
      const moved = loadNavigation || refreshMeta();
      if (moved) { episodes = 0; return { navigated_at_load: moved }; }
    }
    resetRefs();
    const info = window.QWEB.reset(seed, options || {});
    return assign(observeRows(opts), { instruction: info });
  }

  function stepRows(action, opts) {
    // Only a task with a settle time reads the page's clock object (user forms never do).
    const clock = opts && opts.settle_ms > 0 ? window.__qwebClock : null;
    const settleMs = clock && typeof clock.settle === 'function' ? opts.settle_ms : 0;
    const mark = settleMs ? clock.mark() : 0;
    let invalid = null;
    try {
      invalid = perform(action);
    } catch (e) {
      invalid = 'action raised: ' + (e && e.message ? e.message : toStr(e));
    }
    if (window.QWEB) window.QWEB.advanceClock(opts && opts.step_ms != null ? opts.step_ms : 100);
    if (settleMs) clock.settle(mark, settleMs);
    const before = lastPage;
    const out = observeRows(opts);
    // Only an action that changed the page marks its element: clicking the tab already shown
    // would otherwise make a new state out of nothing and let the loop memory take it again.
    if (!invalid && lastPage !== before) {
      weakSetAdd(acted, mapGet(byRef, action.ref));
      const rows = out.dom.rows;
      for (let i = 0; i < rows.length; i++) if (rows[i][0] === action.ref) out.dom.acted[i] = 1;
    }
    out.invalid = invalid;
    out.navigated = navigating;
    return out;
  }

  function describeElement(el) {
    const id = el.id ? '#' + el.id : '';
    return strLower(toStr(el.tagName)) + id;
  }

  /** The oracle's next action as {kind, ref, field, target} (field: instruction index). */
  function oracleAction(items, finish) {
    const a = window.QWEB.oracleAction(items == null ? null : items, finish);
    if (!a) return null;
    const fields = window.QWEB.describe().fields;
    let field = -1;
    if (a.kind === 'type') {
      for (let i = 0; i < fields.length; i++) if (fields[i][0] === a.field) { field = i; break; }
      if (field < 0) throw new ErrorCtor('oracle typed unknown field ' + stringify(a.field));
    }
    return { kind: a.kind, ref: refFor(a.element), field: field, target: describeElement(a.element) };
  }

  /** Run the oracle in the page on the given goal items (curriculum warm-start). */
  function runOracleRows(items, maxActions, opts) {
    const fields = window.QWEB.describe().fields;
    let n = 0;
    for (; n < maxActions; n++) {
      const a = oracleAction(items, false);
      if (!a) break;
      const text = a.field >= 0 ? fields[a.field][1] : '';
      const bad = perform({ kind: a.kind, ref: a.ref, text: text });
      if (bad) throw new ErrorCtor('oracle action invalid: ' + bad);
      window.QWEB.advanceClock(opts && opts.step_ms != null ? opts.step_ms : 100);
    }
    return assign(observeRows(opts), { actions: n });
  }

  function reset(seed, options, opts) { return readable(resetRows(seed, options, opts)); }
  function observe(opts) { return readable(observeRows(opts)); }
  function step(action, opts) { return readable(stepRows(action, opts)); }
  function runOracle(items, maxActions, opts) { return readable(runOracleRows(items, maxActions, opts)); }

  // @include snapshot.js

  const METHODS = {
    __proto__: null,
    extract: extract, reset: resetRows, step: stepRows, observe: observeRows, perform: perform,
    oracleAction: oracleAction, runOracle: runOracleRows, snapshot: snapshot,
  };

  // JSON.stringify calls toJSON on objects and arrays; a page (Prototype.js did) may put one on
  // Object.prototype or Array.prototype. Such a toJSON is set aside while the driver writes JSON.
  function json(value, replacer) {
    if (!hasOwn(ObjectProto, 'toJSON') && !hasOwn(ArrayProto, 'toJSON')) return stringify(value, replacer);
    const saved = [];
    const protos = [ObjectProto, ArrayProto];
    for (let i = 0; i < 2; i++) {
      const d = getOwnPropertyDescriptor(protos[i], 'toJSON');
      if (d !== undefined && d.configurable) { saved[i] = d; delete protos[i].toJSON; }
    }
    try {
      return stringify(value, replacer);
    } finally {
      for (let i = 0; i < 2; i++) if (saved[i] !== undefined) defineProperty(protos[i], 'toJSON', saved[i]);
    }
  }

  /** The environment's one entry point: a JSON [method, args] in, a JSON answer out. */
  function call(question) {
    space = RegExpProto.exec === regexpExec ? SPACE : SPACE_PINNED;
    const q = parse(question);
    const fn = METHODS[q[0]];
    if (typeof fn !== 'function') throw new ErrorCtor('qweb driver has no method ' + stringify(q[0]));
    const result = apply(fn, undefined, q[1]);
    return json(result === undefined ? null : result);
  }

  const api = freeze({
    call: call, extract: extract, reset: reset, step: step, observe: observe, perform: perform,
    oracleAction: oracleAction, runOracle: runOracle, snapshot: snapshot, refFor: refFor,
    rootElement: rootElement,
  });
  defineProperty(window, '__qweb', { value: api, writable: false, configurable: false, enumerable: false });
})(/* browser_env.elements.driver_constants(), put in by driver_script */ QWEB_ELEMENTS);
