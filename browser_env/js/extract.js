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

  // A closed <select> shows one option at a time and its list on a click: a user reads the
  // options as separate entries, and textContent runs them together when a script built them.
  function optionsText(el) {
    let s = '';
    const options = el.options;
    for (let i = 0; i < options.length; i++) s += (i > 0 ? ' ' : '') + options[i].textContent;
    return s;
  }

  // A form control's accessible name as a screen reader reads it out (the WAI accessible-name
  // order, shortened): the text of the elements its aria-labelledby names, else its aria-label,
  // else the text of its <label>s (label for=, or one wrapping it; the controls inside left out),
  // else its title. Read for the tasks that ask (opts.label_names: the form pages), where a field
  // is named by a label beside it as often as by words on the box itself. With opts.nearby_labels,
  // a control that still has no name takes the words a user reads beside it (nearbyText).
  let labelNames = false;
  let nearbyLabels = false;
  const LABEL_SKIP = lookup(['INPUT', 'SELECT', 'TEXTAREA', 'BUTTON', 'SCRIPT', 'STYLE']);
  function labelText(node) {
    let s = '';
    const nodes = node.childNodes;
    for (let i = 0; i < nodes.length; i++) {
      const c = nodes[i];
      if (c.nodeType === 3) s += c.nodeValue;
      else if (c.nodeType === 1 && LABEL_SKIP[c.tagName] !== true) s += ' ' + labelText(c) + ' ';
    }
    return s;
  }
  function accessibleName(el) {
    const ids = getAttr(el, 'aria-labelledby');
    if (ids) {
      let s = '';
      const words = strTrim(ids);
      let start = 0;
      for (let i = 0; i <= words.length; i++) {
        if (i < words.length && strCharCode(words, i) > 32) continue;
        if (i > start) { const named = getById(document, strSlice(words, start, i)); if (named) s += ' ' + labelText(named); }
        start = i + 1;
      }
      if (strTrim(s)) return s;
    }
    const aria = getAttr(el, 'aria-label');
    if (aria) return aria;
    const labelsOf = LABELS_OF[el.tagName];
    if (labelsOf !== undefined) {
      const labels = labelsOf(el);
      let s = '';
      for (let i = 0; i < labels.length; i++) s += ' ' + labelText(labels[i]);
      if (strTrim(s)) return s;
    }
    const title = getAttr(el, 'title');
    if (title) return title;
    return nearbyLabels && NEARBY[el.tagName] === true && !(el.tagName === 'INPUT' && NOT_NAMED_NEARBY[strLower(toStr(el.type))] === true)
      ? nearbyText(el) : '';
  }

  // The words beside a control that names nothing itself: the text of the smallest element around
  // it that holds no other control, at most NEARBY_UP levels up and below the task area (a table
  // row's header cell, a field's label div before or after the box). None when the first element
  // around it with text also holds another control: then the words are not this box's alone.
  const NEARBY = lookup(['INPUT', 'SELECT', 'TEXTAREA']);
  const NOT_NAMED_NEARBY = lookup(['hidden', 'submit', 'button', 'reset', 'image']);
  const CONTROL_TAGS = lookup(['INPUT', 'SELECT', 'TEXTAREA', 'BUTTON']);
  const NEARBY_UP = 3;
  function controlsIn(node, most) {
    let n = 0;
    const kids = node.children;
    for (let i = 0; i < kids.length && n <= most; i++) {
      const c = kids[i];
      if (CONTROL_TAGS[c.tagName] === true) { if (!(c.tagName === 'INPUT' && strLower(toStr(c.type)) === 'hidden')) n++; }
      else if (SKIP[c.tagName] !== true) n += controlsIn(c, most - n);
    }
    return n;
  }
  function nearbyText(el) {
    const root = rootElement();
    let p = el.parentElement;
    for (let up = 0; up < NEARBY_UP && p !== null && p !== root && p !== document.body; up++, p = p.parentElement) {
      if (controlsIn(p, 1) > 1) return '';
      const s = labelText(p);
      if (strTrim(s)) return s;
    }
    return '';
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
    aria_label: function (el) {
      return clean(labelNames ? accessibleName(el) : getAttr(el, 'aria-label') || getAttr(el, 'title') || '', 200);
    },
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
  const TEXT_AT = 3 + indexOfWord(ATTRIBUTES, 'text'); // the row column of `text`
  // An element row: ref, parent, depth, the text attributes in ATTRIBUTES' order, the 0/1 flags
  // of ELEMENTS.row_flags (browser_env/elements.py's ELEMENT_ROW_FLAGS), then the box's x, y,
  // width and height. Rows are what the environment's calls answer with (no key names, one
  // JSON text per tree); `extract` turns them into element dicts for everyone else.
  const ROW_FLAGS = ['checked', 'selected', 'focused', 'visible', 'leaf'];
  const FLAGS_AT = 3 + ATTRIBUTES.length;
  const LEAF_AT = FLAGS_AT + 4;
  const BOX_AT = FLAGS_AT + ROW_FLAGS.length;
  if (stringify(ELEMENTS.row_flags) !== stringify(ROW_FLAGS)) {
    throw new ErrorCtor('qweb driver writes the row flags ' + stringify(ROW_FLAGS) + ', not ' + stringify(ELEMENTS.row_flags));
  }
  function indexOfWord(words, word) {
    for (let i = 0; i < words.length; i++) if (words[i] === word) return i;
    throw new ErrorCtor('qweb driver needs the element attribute ' + stringify(word));
  }

  /**
   * The element tree in document (pre-)order as rows, at most opts.cap of them, with `acted`
   * (0/1 per row: the episode's steps changed the page through this element) kept apart.
   * Invisible subtrees are skipped unless opts.include_hidden.
   */
  function extractRows(opts) {
    opts = opts || {};
    const cap = opts.cap || 100;
    const includeHidden = Boolean(opts.include_hidden);
    const textLen = opts.text_length || 120;
    labelNames = opts.label_names === true;
    nearbyLabels = labelNames && opts.nearby_labels === true;
    const rows = [];
    const actedRows = [];
    const els = [];
    let dropped = 0;
    let hidden = 0;
    const active = document.activeElement;
    const root = rootElement();
    if (!root) return { rows: rows, acted: actedRows, dropped: 0, hidden: 0, total: 0, cap: cap };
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
      if (rows.length >= cap) { dropped++; continue; }
      const ref = refFor(el);
      const rect = getRect(el);
      const tag = strLower(el.tagName);
      const row = [ref, parent, depth];
      let n = 3;
      for (let k = 0; k < READ.length; k++) { const v = READ[k](el, tag); row[n++] = typeof v === 'string' ? v : toStr(v); }
      row[n++] = el.checked ? 1 : 0; row[n++] = el.selected ? 1 : 0; row[n++] = el === active ? 1 : 0;
      row[n++] = vis ? 1 : 0; row[n++] = 1;
      row[n++] = rect.x; row[n++] = rect.y; row[n++] = rect.width; row[n++] = rect.height;
      actedRows[rows.length] = weakSetHas(acted, el) ? 1 : 0;
      els[rows.length] = el;
      rows[rows.length] = row;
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
    for (let i = 0; i < rows.length; i++) if (rows[i][1] >= 0) hasChild[rows[i][1]] = true;
    for (let i = 0; i < rows.length; i++) {
      const row = rows[i];
      const leaf = hasChild[row[0]] !== true;
      row[LEAF_AT] = leaf ? 1 : 0;
      const el = els[i];
      row[TEXT_AT] = clean(!leaf ? ownText(el) : el.tagName === 'SELECT' ? optionsText(el) : el.textContent, textLen);
    }
    return { rows: rows, acted: actedRows, dropped: dropped, hidden: hidden, total: rows.length + dropped, cap: cap };
  }

  // Element dicts are made by `new ElementDict()`: their prototype chain does not reach
  // Object.prototype, so a setter a page put there never sees their keys being written.
  function ElementDict() {}
  ElementDict.prototype = create(null);

  /** Element dicts of extractRows' rows: ref, parent, depth, attributes, flags (booleans), bbox. */
  function elementDicts(tree) {
    const out = [];
    const rows = tree.rows;
    for (let i = 0; i < rows.length; i++) {
      const row = rows[i];
      const node = new ElementDict();
      node.ref = row[0]; node.parent = row[1]; node.depth = row[2];
      for (let k = 0; k < ATTRIBUTES.length; k++) node[ATTRIBUTES[k]] = row[3 + k];
      node.checked = row[FLAGS_AT] === 1; node.selected = row[FLAGS_AT + 1] === 1;
      node.focused = row[FLAGS_AT + 2] === 1; node.visible = row[FLAGS_AT + 3] === 1;
      node.acted = tree.acted[i] === 1;
      node.bbox = [row[BOX_AT], row[BOX_AT + 1], row[BOX_AT + 2], row[BOX_AT + 3]];
      node.leaf = row[LEAF_AT] === 1;
      out[out.length] = node;
    }
    return out;
  }

  /** The element tree as element dicts (see extractRows), at most opts.cap of them. */
  function extract(opts) {
    const tree = extractRows(opts);
    return { elements: elementDicts(tree), dropped: tree.dropped, hidden: tree.hidden, total: tree.total, cap: tree.cap };
  }
