// qweb driver, part: the element tree. browser_env.browser.driver_script joins the parts into
// driver.js's one function scope, so names are shared with the other parts.
//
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

  // What a page shows at the top level of <body>, outside the task area: widget libraries move
  // their pop-ups there (jQuery UI appends dialogs, date pickers and autocomplete menus to <body>),
  // and a user sees them as part of the page. The official core's own furniture is left out, as its
  // getDOMInfo leaves it out: the reward display, click canvas, start cover and the query. So is
  // what only a screen reader reads: a live region clipped to a pixel or less (jQuery UI's
  // autocomplete keeps one there, saying "No search results." long after its episode).
  const FURNITURE = lookup(['reward-display', 'click-canvas', 'sync-task-cover', 'query']);
  function popupRoots(root) {
    const body = document.body;
    const out = [];
    if (!body || root === body) return out;
    let holder = root;
    while (holder.parentElement !== null && holder.parentElement !== body) holder = holder.parentElement;
    if (holder.parentElement !== body) return out;
    const kids = body.children;
    for (let i = 0; i < kids.length; i++) {
      const c = kids[i];
      if (c === holder || SKIP[c.tagName] === true || FURNITURE[c.id] === true) continue;
      const rect = getRect(c);
      if (rect.width > 1 && rect.height > 1) out[out.length] = c;
    }
    return out;
  }

  // How each text attribute of an element dict is read: (element, lower-case tag) -> string.
  // Which attributes there are, and their order, is browser_env/elements.py's ELEMENT_ATTRIBUTES
  // (ELEMENTS.attributes); `text` is filled in once the leaves are known.
  const READERS = {
    __proto__: null,
    tag: function (el, tag) { return tag; },
    text: function () { return ''; },
    value: function (el, tag) {
      return tag === 'input' || tag === 'textarea' || tag === 'select' ? toStr(el.value == null ? '' : el.value) : '';
    },
    id: function (el) { return el.id || ''; },
    class: function (el) { return typeof el.className === 'string' ? clean(el.className, 200) : ''; },
    name: function (el) { return getAttr(el, 'name') || ''; },
    type: function (el) { return getAttr(el, 'type') || ''; },
    placeholder: function (el) { return getAttr(el, 'placeholder') || ''; },
    aria_label: function (el) { return clean(getAttr(el, 'aria-label') || getAttr(el, 'title') || '', 200); },
  };
  const ATTRIBUTES = ELEMENTS.attributes;
  const READ = [];
  for (let i = 0; i < ATTRIBUTES.length; i++) {
    READ[i] = READERS[ATTRIBUTES[i]];
    if (typeof READ[i] !== 'function') throw new ErrorCtor('qweb driver cannot read element attribute ' + stringify(ATTRIBUTES[i]));
  }
  if (keys(READERS).length !== ATTRIBUTES.length) {
    throw new ErrorCtor('qweb driver reads attributes browser_env/elements.py does not name: ' + stringify(keys(READERS)));
  }
  // Element dicts are made by `new ElementDict()`: their prototype chain does not reach
  // Object.prototype, so a setter a page put there never sees their keys being written.
  function ElementDict() {}
  ElementDict.prototype = create(null);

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
    // A flat stack of (element, parent ref, depth) triples, popped in document order. The
    // pop-ups at the bottom come out after the area's subtree, as the root's last children.
    const stack = [];
    let top = 0;
    const popups = popupRoots(root);
    if (popups.length > 0) {
      const rootRef = refFor(root);
      for (let i = popups.length - 1; i >= 0; i--) {
        stack[top++] = popups[i]; stack[top++] = rootRef; stack[top++] = 1;
      }
    }
    stack[top++] = root; stack[top++] = -1; stack[top++] = 0;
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
      const node = new ElementDict();
      node.ref = ref; node.parent = parent; node.depth = depth;
      for (let k = 0; k < READ.length; k++) node[ATTRIBUTES[k]] = READ[k](el, tag);
      node.checked = Boolean(el.checked); node.selected = Boolean(el.selected);
      node.focused = el === active; node.visible = vis; node.acted = weakSetHas(acted, el);
      node.bbox = [rect.x, rect.y, rect.width, rect.height]; node.leaf = true;
      out[out.length] = node;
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
