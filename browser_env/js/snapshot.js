// qweb driver, part: the page as HTML with its live state. browser_env.browser.driver_script
// joins the parts into driver.js's one function scope, so names are shared with the other parts.
//
  const SNAPSHOT_KEYS = ['ref', 'visible', 'bbox', 'value', 'checked', 'selected', 'focused', 'acted', 'name'];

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
      if (opts && opts.label_names === true) attrs['data-qweb-name'] = n.aria_label; // the accessible name
      for (const k in attrs) if (hasOwn(attrs, k)) setAttr(el, k, attrs[k]);
      marked[marked.length] = el;
    }
    const html = '<!DOCTYPE html>\n' + document.documentElement.outerHTML;
    for (let i = 0; i < marked.length; i++) {
      for (let j = 0; j < SNAPSHOT_KEYS.length; j++) removeAttr(marked[i], 'data-qweb-' + SNAPSHOT_KEYS[j]);
    }
    return html;
  }
