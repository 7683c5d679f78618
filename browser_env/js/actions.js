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

  // Boxes whose value the browser keeps in its own format: a partial value never sticks, so
  // typing them one character at a time into `value` leaves them empty. Date and time boxes
  // take what a keyboard user's segments make of the text; the others the text whole.
  const DATE_LIKE = lookup(['date', 'month', 'week', 'time', 'datetime-local']);

  // The digit runs of a text, in a null-prototype record (a page may put setters on Array.prototype).
  function digitGroups(text) {
    const groups = { __proto__: null, length: 0 };
    let run = '';
    for (let i = 0; i <= text.length; i++) {
      const code = i < text.length ? strCharCode(text, i) : -1;
      if (code >= 48 && code <= 57) { run += text[i]; continue; }
      if (run !== '') { groups[groups.length++] = run; run = ''; }
    }
    return groups;
  }

  function pad(digits, width) {
    while (digits.length < width) digits = '0' + digits;
    return digits;
  }

  /** A date box's value (yyyy-mm-dd) from what a keyboard user types into its segments. */
  function dateValue(text) {
    // What Chromium's en-US date box does with keys: month, day and year segments, in that
    // order (03/15/2016 or 03152016), or the value's own order (2016-03-15).
    const g = digitGroups(text);
    if (g.length === 1 && g[0].length === 8) {
      g[2] = strSlice(g[0], 4); g[1] = strSlice(g[0], 2, 4); g[0] = strSlice(g[0], 0, 2); g.length = 3;
    }
    if (g.length !== 3) return '';
    if (g[0].length === 4) return g[0] + '-' + pad(g[1], 2) + '-' + pad(g[2], 2);
    return pad(g[2], 4) + '-' + pad(g[0], 2) + '-' + pad(g[1], 2);
  }

  /** A time box's value (HH:MM, 24 hours) from what a keyboard user types into its segments. */
  function timeValue(text) {
    // Chromium's en-US time box: hour and minute segments, then AM/PM (8:04 PM, 8:04PM, 0804PM),
    // or the value's own 24-hour form (20:04). Anything else leaves the box empty.
    const g = digitGroups(text);
    if (g.length === 1 && g[0].length >= 3 && g[0].length <= 4) {
      g[1] = strSlice(g[0], g[0].length - 2); g[0] = strSlice(g[0], 0, g[0].length - 2); g.length = 2;
    }
    if (g.length < 2 || g[0].length > 2 || g[1].length > 2) return '';
    let half = '';
    for (let i = 0; i < text.length; i++) {
      const code = strCharCode(text, i);
      if (code === 65 || code === 97) half = 'am';
      else if (code === 80 || code === 112) half = 'pm';
    }
    let hour = +g[0];
    const minute = +g[1];
    if (half !== '' && (hour < 1 || hour > 12)) return '';
    if (half === 'pm' && hour < 12) hour += 12;
    if (half === 'am' && hour === 12) hour = 0;
    if (hour > 23 || minute > 59) return '';
    return pad('' + hour, 2) + ':' + pad('' + minute, 2);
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
    const dateType = tag === 'INPUT' ? strLower(getAttr(el, 'type') || '') : '';
    if (DATE_LIKE[dateType] === true) {
      // The keys go to the page; the box takes the whole value at the end, as its segments do.
      for (let i = 0; i < chars.length; i++) {
        fire(el, 'keydown', KeyboardEventCtor, { key: chars[i] });
        fire(el, 'keyup', KeyboardEventCtor, { key: chars[i] });
      }
      el.value = dateType === 'date' ? dateValue(chars) : dateType === 'time' ? timeValue(chars) : chars;
      fire(el, 'input', InputEventCtor, { data: chars, inputType: 'insertText' });
      fire(el, 'change', EventCtor);
      return true;
    }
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
