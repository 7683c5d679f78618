// qweb driver: injected into every page before its own scripts run.
//
// One call per environment step: perform the action, advance the page clock,
// read the task status and extract the element tree. Element refs are small
// integers, stable for the life of an episode (reset clears them).
(function () {
  'use strict';
  if (window.__qweb) return;

  let refOf = new WeakMap();
  let byRef = new Map();
  let nextRef = 0;
  let acted = new WeakSet(); // elements this episode's steps clicked or typed into, changing the page
  let lastPage = null; // the last extracted tree as text, acted marks left out

  function resetRefs() {
    refOf = new WeakMap(); byRef = new Map(); nextRef = 0; navigating = null; acted = new WeakSet();
  }

  // Leaving the task page (a real link, a form submit, a new window) ends the
  // episode; these listeners run last, after the page's own handlers.
  let navigating = null;
  window.addEventListener('click', function (ev) {
    if (ev.defaultPrevented || !ev.target || !ev.target.closest) return;
    const a = ev.target.closest('a[href]');
    if (!a) return;
    const to = new URL(a.getAttribute('href'), location.href);
    if (a.target && a.target !== '_self') navigating = 'link opens a new window: ' + to.href;
    else if (to.href.split('#')[0] !== location.href.split('#')[0]) navigating = 'link to ' + to.href;
  }, false);
  window.addEventListener('submit', function (ev) { if (!ev.defaultPrevented) navigating = 'form submitted'; }, false);
  window.open = function (url) { navigating = 'window.open(' + String(url) + ')'; return null; };

  function refFor(el) {
    let r = refOf.get(el);
    if (r === undefined) { r = nextRef++; refOf.set(el, r); byRef.set(r, el); }
    return r;
  }

  const SKIP = new Set(['SCRIPT', 'STYLE', 'NOSCRIPT', 'TEMPLATE', 'META', 'LINK', 'HEAD', 'TITLE', 'BR']);
  const SPACE = /\s+/g;
  const clean = function (s, n) { s = (s || '').replace(SPACE, ' ').trim(); return s.length > n ? s.slice(0, n) : s; };

  function isVisible(el) {
    if (el.checkVisibility && !el.checkVisibility({ checkVisibilityCSS: true })) return false;
    if (el.tagName === 'INPUT' && el.type === 'hidden') return false;
    return true;
  }

  function ownText(el) {
    let s = '';
    for (const n of el.childNodes) if (n.nodeType === 3) s += n.nodeValue;
    return s;
  }

  function rootElement() { return document.getElementById('area') || document.body; }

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
    const stack = [[root, -1, 0]];
    while (stack.length) {
      const [el, parent, depth] = stack.pop();
      if (SKIP.has(el.tagName)) continue;
      const vis = isVisible(el);
      if (!vis && !includeHidden) { hidden++; continue; }
      if (out.length >= cap) { dropped++; continue; }
      const ref = refFor(el);
      const rect = el.getBoundingClientRect();
      const kids = [];
      for (const c of el.children) if (!SKIP.has(c.tagName)) kids.push(c);
      const tag = el.tagName.toLowerCase();
      const hasValue = tag === 'input' || tag === 'textarea' || tag === 'select';
      const node = {
        ref: ref, parent: parent, depth: depth, tag: tag,
        text: '', value: hasValue ? String(el.value == null ? '' : el.value) : '',
        id: el.id || '', class: typeof el.className === 'string' ? clean(el.className, 200) : '',
        name: el.getAttribute('name') || '', type: el.getAttribute('type') || '',
        placeholder: el.getAttribute('placeholder') || '',
        aria_label: clean(el.getAttribute('aria-label') || el.getAttribute('title') || '', 200),
        checked: Boolean(el.checked), selected: Boolean(el.selected),
        focused: el === active, visible: vis, acted: acted.has(el),
        bbox: [rect.x, rect.y, rect.width, rect.height], leaf: true,
      };
      const index = out.length;
      out.push(node);
      // Push children in reverse so they pop in document order.
      let pushed = 0;
      for (let i = kids.length - 1; i >= 0; i--) { stack.push([kids[i], ref, depth + 1]); pushed++; }
      node._kids = pushed;
      node._index = index;
    }
    // A leaf has no extracted children; leaves carry their whole text.
    const hasChild = new Set();
    for (const n of out) if (n.parent >= 0) hasChild.add(n.parent);
    for (const n of out) {
      n.leaf = !hasChild.has(n.ref);
      const el = byRef.get(n.ref);
      n.text = clean(n.leaf ? el.textContent : ownText(el), textLen);
      delete n._kids; delete n._index;
    }
    return { elements: out, dropped: dropped, hidden: hidden, total: out.length + dropped, cap: cap };
  }

  function centre(el) {
    const r = el.getBoundingClientRect();
    return { clientX: r.x + r.width / 2, clientY: r.y + r.height / 2 };
  }

  function fire(el, type, Ctor, init) {
    el.dispatchEvent(new Ctor(type, Object.assign({ bubbles: true, cancelable: true, composed: true, view: window }, init || {})));
  }

  function click(el) {
    const at = centre(el);
    fire(el, 'pointerdown', PointerEvent, at);
    fire(el, 'mousedown', MouseEvent, at);
    if (el.focus) el.focus();
    fire(el, 'pointerup', PointerEvent, at);
    fire(el, 'mouseup', MouseEvent, at);
    // HTMLElement.click() runs activation behaviour (checkboxes, labels, links).
    if (el.click) el.click(); else fire(el, 'click', MouseEvent, at);
  }

  function typeInto(el, text) {
    if (el.focus) el.focus();
    const tag = el.tagName;
    if (tag === 'SELECT') {
      const want = clean(text, 1000).toLowerCase();
      for (const o of el.options) {
        if (clean(o.textContent, 1000).toLowerCase() === want || o.value.toLowerCase() === want) { el.value = o.value; break; }
      }
      fire(el, 'input', Event); fire(el, 'change', Event);
      return true;
    }
    const TEXTUAL = ['text', 'password', 'email', 'search', 'tel', 'url', 'number', 'date', 'time', 'datetime-local', 'month', 'week'];
    const textual = tag === 'TEXTAREA' || (tag === 'INPUT' && TEXTUAL.indexOf((el.type || 'text').toLowerCase()) >= 0);
    const editable = textual && !el.readOnly && !el.disabled;
    if (!editable && !el.isContentEditable) return false;
    // Replace the content, one character at a time so key handlers see it.
    if (el.isContentEditable) el.textContent = ''; else el.value = '';
    fire(el, 'input', InputEvent, { inputType: 'deleteContentBackward' });
    for (const ch of String(text)) {
      fire(el, 'keydown', KeyboardEvent, { key: ch });
      if (el.isContentEditable) el.textContent += ch; else el.value += ch;
      fire(el, 'input', InputEvent, { data: ch, inputType: 'insertText' });
      fire(el, 'keyup', KeyboardEvent, { key: ch });
    }
    fire(el, 'change', Event);
    return true;
  }

  /** Perform {kind, ref, text}; returns null or the reason it was invalid. */
  function perform(action) {
    const el = byRef.get(action.ref);
    if (!el) return 'no element with ref ' + action.ref;
    if (!el.isConnected) return 'element ' + action.ref + ' is no longer in the page';
    if (!isVisible(el)) return 'element ' + action.ref + ' is not visible';
    if (action.kind === 'click') { click(el); return null; }
    if (action.kind === 'type') return typeInto(el, action.text) ? null : 'element ' + action.ref + ' (' + el.tagName.toLowerCase() + ') does not take text';
    return 'unknown action kind ' + JSON.stringify(action.kind);
  }

  function taskStatus() {
    if (!window.QWEB) return { done: false, success: false, potential: 0, satisfied: [], time_ms: 0, error: 'page has no qweb runtime' };
    return window.QWEB.status();
  }

  function pageText(dom) {
    return JSON.stringify(dom.elements, function (k, v) { return k === 'acted' ? undefined : v; });
  }

  function observe(opts) {
    const dom = extract(opts);
    lastPage = pageText(dom);
    return { status: taskStatus(), dom: dom };
  }

  function reset(seed, options, opts) {
    if (!window.QWEB) throw new Error('page has no qweb runtime (window.QWEB missing)');
    resetRefs();
    const info = window.QWEB.reset(seed, options || {});
    return Object.assign(observe(opts), { instruction: info });
  }

  function step(action, opts) {
    let invalid = null;
    try {
      invalid = perform(action);
    } catch (e) {
      invalid = 'action raised: ' + (e && e.message ? e.message : String(e));
    }
    if (window.QWEB) window.QWEB.advanceClock(opts && opts.step_ms != null ? opts.step_ms : 100);
    const before = lastPage;
    const out = observe(opts);
    // Only an action that changed the page marks its element: clicking the tab already shown
    // would otherwise make a new state out of nothing and let the loop memory take it again.
    if (!invalid && lastPage !== before) {
      acted.add(byRef.get(action.ref));
      for (const n of out.dom.elements) if (n.ref === action.ref) n.acted = true;
    }
    return Object.assign(out, { invalid: invalid, navigated: navigating });
  }

  /** The oracle's next action as {kind, ref, field} (field: instruction index). */
  function oracleAction(items, finish) {
    const a = window.QWEB.oracleAction(items == null ? null : items, finish);
    if (!a) return null;
    const fields = window.QWEB.describe().fields;
    let field = -1;
    if (a.kind === 'type') {
      field = fields.findIndex(function (kv) { return kv[0] === a.field; });
      if (field < 0) throw new Error('oracle typed unknown field ' + JSON.stringify(a.field));
    }
    return { kind: a.kind, ref: refFor(a.element), field: field };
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
      if (bad) throw new Error('oracle action invalid: ' + bad);
      window.QWEB.advanceClock(opts && opts.step_ms != null ? opts.step_ms : 100);
    }
    return Object.assign(observe(opts), { actions: n });
  }

  /**
   * The page as HTML with live state written into attributes, so a static
   * parser can rebuild the same tree (values, visibility and boxes cannot be
   * read from markup alone).
   */
  function snapshot(opts) {
    const tree = extract(Object.assign({}, opts || {}, { include_hidden: true, cap: 100000 }));
    const marked = [];
    for (const n of tree.elements) {
      const el = byRef.get(n.ref);
      const attrs = {
        'data-qweb-ref': String(n.ref), 'data-qweb-visible': n.visible ? '1' : '0',
        'data-qweb-bbox': n.bbox.map(function (v) { return Math.round(v * 100) / 100; }).join(','),
        'data-qweb-value': n.value, 'data-qweb-checked': n.checked ? '1' : '0',
        'data-qweb-selected': n.selected ? '1' : '0', 'data-qweb-focused': n.focused ? '1' : '0',
        'data-qweb-acted': n.acted ? '1' : '0',
      };
      for (const k in attrs) el.setAttribute(k, attrs[k]);
      marked.push(el);
    }
    const html = '<!DOCTYPE html>\n' + document.documentElement.outerHTML;
    for (const el of marked) {
      for (const k of ['ref', 'visible', 'bbox', 'value', 'checked', 'selected', 'focused', 'acted']) el.removeAttribute('data-qweb-' + k);
    }
    return html;
  }

  window.__qweb = {
    extract: extract, reset: reset, step: step, observe: observe, perform: perform,
    oracleAction: oracleAction, runOracle: runOracle, snapshot: snapshot, refFor: refFor,
    rootElement: rootElement,
  };
})();
