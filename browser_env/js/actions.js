// qweb driver, part: the actions (click, type). browser_env.browser.driver_script joins the
// parts into driver.js's one function scope, so names are shared with the other parts.
//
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

  // browser_env/elements.py's takes_text on the live element, read from the same tag and `type`
  // attribute an element dict shows (ELEMENTS.text_input_types is its TEXT_INPUT_TYPES).
  const TEXT_INPUT = lookup(ELEMENTS.text_input_types);
  function takesText(el) {
    const tag = el.tagName;
    if (tag === 'INPUT') return TEXT_INPUT[strLower(getAttr(el, 'type') || '')] === true;
    return tag === 'TEXTAREA' || tag === 'SELECT';
  }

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
    // What the element dict cannot show: read-only and disabled controls take no text, the
    // page's own editable regions do.
    const editable = takesText(el) && !el.readOnly && !el.disabled;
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
