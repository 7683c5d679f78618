// qweb driver: injected into every page before its own scripts run.
//
// One call per environment step: perform the action, advance the page clock,
// read the task status and extract the element tree. Element refs are small
// integers, stable for the life of an episode (reset clears them).
//
// A page may replace any global it likes (JSON.stringify, Array.prototype.push,
// document.querySelector, ...), before or after the driver runs. The driver therefore
// takes its own references to every built-in function it calls while it runs first,
// and calls only those; `__qweb` itself cannot be replaced. What it reads through DOM
// attributes (tagName, value, children) is the page's DOM as the page presents it.
(function () {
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

  // Leaving the task page (a real link, a form submit, a new window, location=, a meta
  // refresh) ends the episode. The click and submit listeners run last, after the page's
  // own handlers; the sandbox keeps the document where it is (the navigation is cancelled
  // here, or answered 204 by the request route), so only the environment loads pages.
  let navigating = null;
  function noteNavigation(what) {
    if (episodes === 0) { if (loadNavigation === null) loadNavigation = what; } else if (navigating === null) navigating = what;
  }
  function withoutHash(href) { const i = strIndexOf(href, '#'); return i < 0 ? href : strSlice(href, 0, i); }
  const isTop = window.top === window;
  addListener(window, 'click', function (ev) {
    if (ev.defaultPrevented || !ev.target || !ev.target.closest) return;
    const a = closest(ev.target, 'a[href]');
    if (!a) return;
    const to = urlHref(new URLCtor(getAttr(a, 'href'), location.href));
    if (a.target && a.target !== '_self') noteNavigation('link opens a new window: ' + to);
    else if (withoutHash(to) !== withoutHash(location.href)) noteNavigation('link to ' + to);
  }, false);
  addListener(window, 'submit', function (ev) { if (!ev.defaultPrevented) noteNavigation('form submitted'); }, false);
  window.open = function (url) { noteNavigation('window.open(' + toStr(url) + ')'); return null; };
  // form.submit() fires no submit event.
  HTMLFormElement.prototype.submit = function () {
    if (isTop) noteNavigation('form.submit()');
    return apply(formSubmit, this, arguments);
  };
  const nav = isTop ? window.navigation : null;
  if (nav) {
    addListener(nav, 'navigate', function (ev) {
      if (ev.destination.sameDocument) return;
      if (ev.cancelable) preventDefault(ev);
      noteNavigation('navigation to ' + ev.destination.url);
    }, false);
    // A step through history to another document cannot be cancelled (and one to about:blank
    // makes no request); such steps are refused here. Same-document ones (pushState) go ahead.
    const entries = uncurry(Navigation.prototype.entries);
    const currentEntry = uncurry(getOwnPropertyDescriptor(Navigation.prototype, 'currentEntry').get);
    const leaves = function (delta) {
      const list = entries(nav);
      const cur = currentEntry(nav);
      const i = (cur ? cur.index : -1) + delta;
      return delta !== 0 && (i < 0 || i >= list.length || !list[i].sameDocument);
    };
    // What a refused navigation.back() or traverseTo() returns: promises that never settle
    // (a rejected one would surface as the page's own error).
    const PromiseCtor = Promise;
    const refused = function (who) {
      const never = function () { return new PromiseCtor(function () {}); };
      return who === 'history' ? undefined : { committed: never(), finished: never() };
    };
    const guard = function (proto, name, delta, who) {
      const original = proto[name];
      proto[name] = function () {
        const d = delta === null ? +arguments[0] || 0 : delta;
        if (!leaves(d)) return apply(original, this, arguments);
        noteNavigation(who + '.' + name + '(' + (delta === null ? d : '') + ')');
        return refused(who);
      };
    };
    guard(History.prototype, 'back', -1, 'history');
    guard(History.prototype, 'forward', 1, 'history');
    guard(History.prototype, 'go', null, 'history');
    guard(Navigation.prototype, 'back', -1, 'navigation');
    guard(Navigation.prototype, 'forward', 1, 'navigation');
    const traverseTo = Navigation.prototype.traverseTo;
    Navigation.prototype.traverseTo = function (key) {
      const list = entries(nav);
      for (let i = 0; i < list.length; i++) if (list[i].key === key && list[i].sameDocument) return apply(traverseTo, this, arguments);
      noteNavigation('navigation.traverseTo()');
      return refused('navigation');
    };
  }

  function refFor(el) {
    let r = weakMapGet(refOf, el);
    if (r === undefined) { r = nextRef++; weakMapSet(refOf, el, r); mapSet(byRef, r, el); }
    return r;
  }

  const SKIP = lookup(['SCRIPT', 'STYLE', 'NOSCRIPT', 'TEMPLATE', 'META', 'LINK', 'HEAD', 'TITLE', 'BR']);
  const VISIBILITY = freeze({ checkVisibilityCSS: true });
  function clean(s, n) { s = strTrim(regexpReplace(space, s || '', ' ')); return s.length > n ? strSlice(s, 0, n) : s; }

  function isVisible(el) {
    if (checkVisibility !== null && !checkVisibility(el, VISIBILITY)) return false;
    if (el.tagName === 'INPUT' && el.type === 'hidden') return false;
    return true;
  }

  function ownText(el) {
    let s = '';
    const nodes = el.childNodes;
    for (let i = 0; i < nodes.length; i++) if (nodes[i].nodeType === 3) s += nodes[i].nodeValue;
    return s;
  }

  function rootElement() { return getById(document, 'area') || document.body; }

  /**
   * The element tree in document (pre-)order, at most opts.cap elements.
   * Invisible subtrees are skipped unless opts.include_hidden.
   */
  function extract(opts) {
    opts = opts || {};
    const cap = opts.cap || 100;
    const includeHidden = Boolean(opts.include_hidden);
    const textLen = opts.text_length || 120;
    const out = [];
    let dropped = 0;
    let hidden = 0;
    const active = document.activeElement;
    const root = rootElement();
    if (!root) return { elements: out, dropped: 0, hidden: 0, total: 0, cap: cap };
    // A flat stack of (element, parent ref, depth) triples, popped in document order.
    const stack = [root, -1, 0];
    let top = 3;
    while (top > 0) {
      const depth = stack[--top];
      const parent = stack[--top];
      const el = stack[--top];
      if (SKIP[el.tagName] === true) continue;
      const vis = isVisible(el);
      if (!vis && !includeHidden) { hidden++; continue; }
      if (out.length >= cap) { dropped++; continue; }
      const ref = refFor(el);
      const rect = getRect(el);
      const tag = strLower(el.tagName);
      const hasValue = tag === 'input' || tag === 'textarea' || tag === 'select';
      out[out.length] = {
        ref: ref, parent: parent, depth: depth, tag: tag,
        text: '', value: hasValue ? toStr(el.value == null ? '' : el.value) : '',
        id: el.id || '', class: typeof el.className === 'string' ? clean(el.className, 200) : '',
        name: getAttr(el, 'name') || '', type: getAttr(el, 'type') || '',
        placeholder: getAttr(el, 'placeholder') || '',
        aria_label: clean(getAttr(el, 'aria-label') || getAttr(el, 'title') || '', 200),
        checked: Boolean(el.checked), selected: Boolean(el.selected),
        focused: el === active, visible: vis, acted: weakSetHas(acted, el),
        bbox: [rect.x, rect.y, rect.width, rect.height], leaf: true,
      };
      // Push children in reverse so they pop in document order.
      const kids = el.children;
      for (let i = kids.length - 1; i >= 0; i--) {
        const c = kids[i];
        if (SKIP[c.tagName] === true) continue;
        stack[top++] = c; stack[top++] = ref; stack[top++] = depth + 1;
      }
    }
    // A leaf has no extracted children; leaves carry their whole text.
    const hasChild = { __proto__: null };
    for (let i = 0; i < out.length; i++) if (out[i].parent >= 0) hasChild[out[i].parent] = true;
    for (let i = 0; i < out.length; i++) {
      const n = out[i];
      n.leaf = hasChild[n.ref] !== true;
      const el = mapGet(byRef, n.ref);
      n.text = clean(n.leaf ? el.textContent : ownText(el), textLen);
    }
    return { elements: out, dropped: dropped, hidden: hidden, total: out.length + dropped, cap: cap };
  }

  function centre(el) {
    const r = getRect(el);
    return { clientX: r.x + r.width / 2, clientY: r.y + r.height / 2 };
  }

  function fire(el, type, Ctor, init) {
    dispatch(el, new Ctor(type, assign({ bubbles: true, cancelable: true, composed: true, view: window }, init || {})));
  }

  function focus(el) {
    if (isPrototypeOf(HTMLElementProto, el)) htmlFocus(el); else if (el.focus) el.focus();
  }

  function click(el) {
    const at = centre(el);
    fire(el, 'pointerdown', PointerEventCtor, at);
    fire(el, 'mousedown', MouseEventCtor, at);
    focus(el);
    fire(el, 'pointerup', PointerEventCtor, at);
    fire(el, 'mouseup', MouseEventCtor, at);
    // HTMLElement.click() runs activation behaviour (checkboxes, labels, links).
    if (isPrototypeOf(HTMLElementProto, el)) htmlClick(el); else fire(el, 'click', MouseEventCtor, at);
  }

  const TEXTUAL = lookup(['text', 'password', 'email', 'search', 'tel', 'url', 'number', 'date', 'time', 'datetime-local', 'month', 'week']);

  function typeInto(el, text) {
    focus(el);
    const tag = el.tagName;
    if (tag === 'SELECT') {
      const want = strLower(clean(text, 1000));
      const options = el.options;
      for (let i = 0; i < options.length; i++) {
        const o = options[i];
        if (strLower(clean(o.textContent, 1000)) === want || strLower(o.value) === want) { el.value = o.value; break; }
      }
      fire(el, 'input', EventCtor); fire(el, 'change', EventCtor);
      return true;
    }
    const textual = tag === 'TEXTAREA' || (tag === 'INPUT' && TEXTUAL[strLower(el.type || 'text')] === true);
    const editable = textual && !el.readOnly && !el.disabled;
    if (!editable && !el.isContentEditable) return false;
    // Replace the content, one character at a time so key handlers see it.
    if (el.isContentEditable) el.textContent = ''; else el.value = '';
    fire(el, 'input', InputEventCtor, { inputType: 'deleteContentBackward' });
    const chars = toStr(text);
    for (let i = 0; i < chars.length; i++) {
      // One character is one code point: keep surrogate pairs together.
      const code = strCharCode(chars, i);
      const ch = code >= 0xd800 && code < 0xdc00 && i + 1 < chars.length ? strSlice(chars, i, ++i + 1) : chars[i];
      fire(el, 'keydown', KeyboardEventCtor, { key: ch });
      if (el.isContentEditable) el.textContent += ch; else el.value += ch;
      fire(el, 'input', InputEventCtor, { data: ch, inputType: 'insertText' });
      fire(el, 'keyup', KeyboardEventCtor, { key: ch });
    }
    fire(el, 'change', EventCtor);
    return true;
  }

  /** Perform {kind, ref, text}; returns null or the reason it was invalid. */
  function perform(action) {
    const el = mapGet(byRef, action.ref);
    if (!el) return 'no element with ref ' + action.ref;
    if (!el.isConnected) return 'element ' + action.ref + ' is no longer in the page';
    if (!isVisible(el)) return 'element ' + action.ref + ' is not visible';
    if (action.kind === 'click') { click(el); return null; }
    if (action.kind === 'type') return typeInto(el, action.text) ? null : 'element ' + action.ref + ' (' + strLower(el.tagName) + ') does not take text';
    return 'unknown action kind ' + stringify(action.kind);
  }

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

  function withoutActed(k, v) { return k === 'acted' ? undefined : v; }
  function pageText(dom) { return json(dom.elements, withoutActed); }

  function observe(opts) {
    const dom = extract(opts);
    lastPage = pageText(dom);
    return { status: taskStatus(), dom: dom };
  }

  function refreshMeta() {
    const m = querySelector(document, 'meta[http-equiv="refresh" i]');
    return m ? '<meta http-equiv="refresh" content="' + (getAttr(m, 'content') || '') + '">' : null;
  }

  function reset(seed, options, opts) {
    if (!window.QWEB) throw new ErrorCtor('page has no qweb runtime (window.QWEB missing)');
    if (episodes++ === 0) {
      const moved = loadNavigation || refreshMeta();
      if (moved) { episodes = 0; return { navigated_at_load: moved }; }
    }
    resetRefs();
    const info = window.QWEB.reset(seed, options || {});
    return assign(observe(opts), { instruction: info });
  }

  function step(action, opts) {
    let invalid = null;
    try {
      invalid = perform(action);
    } catch (e) {
      invalid = 'action raised: ' + (e && e.message ? e.message : toStr(e));
    }
    if (window.QWEB) window.QWEB.advanceClock(opts && opts.step_ms != null ? opts.step_ms : 100);
    const before = lastPage;
    const out = observe(opts);
    // Only an action that changed the page marks its element: clicking the tab already shown
    // would otherwise make a new state out of nothing and let the loop memory take it again.
    if (!invalid && lastPage !== before) {
      weakSetAdd(acted, mapGet(byRef, action.ref));
      const els = out.dom.elements;
      for (let i = 0; i < els.length; i++) if (els[i].ref === action.ref) els[i].acted = true;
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
  function runOracle(items, maxActions, opts) {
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
    return assign(observe(opts), { actions: n });
  }

  const SNAPSHOT_KEYS = ['ref', 'visible', 'bbox', 'value', 'checked', 'selected', 'focused', 'acted'];

  /**
   * The page as HTML with live state written into attributes, so a static
   * parser can rebuild the same tree (values, visibility and boxes cannot be
   * read from markup alone).
   */
  function snapshot(opts) {
    const tree = extract(assign({}, opts || {}, { include_hidden: true, cap: 100000 }));
    const marked = [];
    const els = tree.elements;
    for (let i = 0; i < els.length; i++) {
      const n = els[i];
      const el = mapGet(byRef, n.ref);
      const b = n.bbox;
      const bbox = [];
      for (let j = 0; j < b.length; j++) bbox[j] = round(b[j] * 100) / 100;
      const attrs = {
        'data-qweb-ref': toStr(n.ref), 'data-qweb-visible': n.visible ? '1' : '0',
        'data-qweb-bbox': bbox[0] + ',' + bbox[1] + ',' + bbox[2] + ',' + bbox[3],
        'data-qweb-value': n.value, 'data-qweb-checked': n.checked ? '1' : '0',
        'data-qweb-selected': n.selected ? '1' : '0', 'data-qweb-focused': n.focused ? '1' : '0',
        'data-qweb-acted': n.acted ? '1' : '0',
      };
      for (const k in attrs) if (hasOwn(attrs, k)) setAttr(el, k, attrs[k]);
      marked[marked.length] = el;
    }
    const html = '<!DOCTYPE html>\n' + document.documentElement.outerHTML;
    for (let i = 0; i < marked.length; i++) {
      for (let j = 0; j < SNAPSHOT_KEYS.length; j++) removeAttr(marked[i], 'data-qweb-' + SNAPSHOT_KEYS[j]);
    }
    return html;
  }

  const METHODS = {
    __proto__: null,
    extract: extract, reset: reset, step: step, observe: observe, perform: perform,
    oracleAction: oracleAction, runOracle: runOracle, snapshot: snapshot,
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
})();
