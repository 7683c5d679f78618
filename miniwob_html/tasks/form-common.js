// Form families, part 2: the page generator every tasks/form-<family>.js shares.
//
// A family declares its fields (canonical instruction key, control kind, label synonyms,
// semantic ids, how its value is drawn), title words, submit words, distractor words and its
// utterance; QWEB_FORMS.defineFamily turns that into a qweb task whose every page is drawn
// from the episode's random stream alone (same seed, same page). Per page it varies:
//   - label words (a synonym per field) and how a field is named: <label for>, a wrapping
//     <label>, a placeholder, an aria-label, or only a nearby text;
//   - field order; ids, names and classes (semantic, random or absent, each on its own);
//   - layout: rows, inline rows, two columns, a table, fieldsets;
//   - distractors: a site search box, extra buttons, links, checkboxes, a second form;
//   - the submit control's words and element (<button>, <input type=submit>, a link);
//   - input types (text vs email/tel/search) and select option values.
// Goal: every field's value is in its box (or widget state), then the main form's submit is
// clicked (only that click ends the episode with success). A distractor form's submit stands
// for leaving the page: what was typed is lost and the episode ends, a failure. Cancel/Clear
// empty the fields. Goal elements carry data-fg="<slot>", which the observation does not show.
(function () {
  'use strict';
  const F = window.QWEB_FORMS;
  if (!F) throw new Error('form families: load form-values.js before form-common.js');
  const LABEL_MODES = ['label', 'label', 'wrap', 'placeholder', 'aria', 'text'];
  const LAYOUTS = ['rows', 'inline', 'columns', 'table', 'fieldset'];
  const NAMING = ['semantic', 'random', 'absent'];
  const ID_CHARS = 'abcdefghijklmnopqrstuvwxyz0123456789';
  const GENERIC_LINKS = ['Home', 'Help', 'Privacy policy', 'Terms of use', 'Contact us', 'About us', 'FAQ'];
  const EXTRA_BUTTONS = [['Cancel', 'clear'], ['Clear', 'clear'], ['Reset', 'clear'], ['Help', 'none'], ['Back', 'none']];
  const ASIDES = [
    { title: 'Newsletter', label: 'Your e-mail', type: 'email', submit: 'Subscribe', id: 'newsletter' },
    { title: 'Have a promo code?', label: 'Promo code', type: 'text', submit: 'Apply', id: 'promo' },
    { title: 'Track an order', label: 'Order number', type: 'text', submit: 'Track', id: 'track' },
    { title: 'Stay in touch', label: 'Email address', type: 'email', submit: 'Sign up', id: 'updates' },
    { title: 'Search the help pages', label: 'Search help', type: 'search', submit: 'Find', id: 'helpsearch' },
  ];
  let ep = null;   // this episode: entries, submit, form

  const el = function (tag, attrs, text) {
    const e = document.createElement(tag);
    for (const k in attrs || {}) if (attrs[k] !== null && attrs[k] !== undefined) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  };
  function randomName(rng) {
    let s = rng.choice(['f', 'i', 'x', 'c', 'fld']);
    for (let i = 0; i < rng.int(4, 8); i++) s += ID_CHARS.charAt(rng.int(0, ID_CHARS.length));
    return s;
  }
  /** An id/name/class value under a naming mode. */
  function named(rng, mode, semantic) {
    if (mode === 'absent') return null;
    return mode === 'semantic' ? semantic : randomName(rng);
  }

  // ------------------------------------------------------------- controls --
  function makeControl(rng, page, entry) {
    const f = entry.spec;
    if (F.widgets && F.widgets[f.kind]) return F.widgets[f.kind].create(rng, page, entry, el);
    let c;
    if (f.kind === 'textarea') c = el('textarea', { rows: '2' });
    else if (f.kind === 'select') c = selectControl(rng, page, entry);
    else c = el('input', { type: rng.choice(f.types || ['text']), autocomplete: 'off' });
    return { control: c, holder: c };
  }

  function selectControl(rng, page, entry) {
    const f = entry.spec;
    const s = el('select');
    s.appendChild(el('option', { value: '' }, rng.choice(f.anyOption)));
    // Other options come from the training list only, so held-out entries never show in training pages.
    const others = F.pool(f.key, f.list, 'training').filter(function (x) { return x !== entry.value; });
    const shown = rng.shuffle(rng.sample(others, rng.int(4, 9)).concat([entry.value]));
    const numeric = rng() < 0.5;
    shown.forEach(function (text, i) {
      const v = numeric ? String(10 + i) : text.toLowerCase();
      s.appendChild(el('option', { value: v }, text));
      if (text === entry.value) entry.accept = [v];
    });
    return s;
  }

  /** The control with its naming words, inside the DOM nodes of its label mode. */
  function fieldNodes(rng, page, entry, labelMode) {
    const f = entry.spec;
    const made = makeControl(rng, page, entry);
    const c = made.control;
    entry.control = c;
    entry.holder = made.holder;
    if (entry.slot) c.setAttribute('data-fg', entry.slot);
    const sem = rng.choice(entry.ids);
    const id = named(rng, page.naming.id, sem);
    if (id) c.id = page.prefix + id;
    const nm = named(rng, page.naming.name, sem.replace(/-/g, '_'));
    if (nm) c.name = nm;
    const cls = named(rng, page.naming.cls, rng.choice(['form-control', 'input', 'field', 'fg-input']));
    if (cls) c.className = cls;
    let mode = labelMode;
    if (mode === 'label' && !c.id) mode = 'wrap';
    if (made.noPlaceholder && mode === 'placeholder') mode = 'label';
    if (mode === 'label' && !c.id) mode = 'wrap';
    entry.labelMode = mode;
    const words = entry.label;
    if ((mode === 'label' || mode === 'wrap' || mode === 'text') && f.hints && !made.noPlaceholder && rng() < 0.25) {
      c.setAttribute('placeholder', rng.choice(f.hints));
    }
    if (mode === 'placeholder') { c.setAttribute('placeholder', words); return { label: null, body: made.holder }; }
    if (mode === 'aria') { c.setAttribute('aria-label', words); return { label: null, body: made.holder }; }
    if (mode === 'wrap') {
      const l = el('label');
      l.appendChild(document.createTextNode(words + ' '));
      l.appendChild(made.holder);
      return { label: null, body: l };
    }
    if (mode === 'label') return { label: el('label', { for: c.id }, words), body: made.holder };
    return { label: el(rng.choice(['span', 'div', 'b']), { class: 'fg-caption' }, words), body: made.holder };
  }

  // --------------------------------------------------------------- layout --
  function layOut(rng, page, entries, nodes) {
    const box = document.createDocumentFragment();
    const row = function (i, cls) {
      const d = el('div', { class: cls });
      if (nodes[i].label) d.appendChild(nodes[i].label);
      d.appendChild(nodes[i].body);
      return d;
    };
    if (page.layout === 'table') {
      const t = el('table', { class: 'fg-table' });
      const body = el('tbody');
      entries.forEach(function (e, i) {
        const tr = el('tr');
        if (nodes[i].label) { const td = el('td'); td.appendChild(nodes[i].label); tr.appendChild(td); }
        const td = el('td', nodes[i].label ? {} : { colspan: '2' });
        td.appendChild(nodes[i].body);
        tr.appendChild(td);
        body.appendChild(tr);
      });
      t.appendChild(body);
      box.appendChild(t);
    } else if (page.layout === 'columns') {
      const g = el('div', { class: 'fg-grid' });
      entries.forEach(function (e, i) { g.appendChild(row(i, e.spec.kind === 'textarea' ? 'fg-cell fg-wide' : 'fg-cell')); });
      box.appendChild(g);
    } else if (page.layout === 'fieldset') {
      const cut = entries.length > 2 && rng() < 0.6 ? rng.int(1, entries.length) : entries.length;
      [[0, cut], [cut, entries.length]].forEach(function (r, k) {
        if (r[0] >= r[1]) return;
        const fs = el('fieldset', { class: 'fg-set' });
        fs.appendChild(el('legend', {}, page.legends[k]));
        for (let i = r[0]; i < r[1]; i++) fs.appendChild(row(i, 'fg-row'));
        box.appendChild(fs);
      });
    } else {
      entries.forEach(function (e, i) { box.appendChild(row(i, page.layout === 'inline' ? 'fg-row fg-inline' : 'fg-row')); });
    }
    return box;
  }

  // ---------------------------------------------------------- distractors --
  function clearFields() {
    for (const e of ep.entries) {
      if (F.widgets && F.widgets[e.spec.kind] && F.widgets[e.spec.kind].clear) F.widgets[e.spec.kind].clear(e);
      else e.control.value = '';
    }
  }
  // Submitting another form would load another page: the main form's entries are lost.
  function leavePage() { clearFields(); QWEB.finish(); }

  function submitControl(rng, page, words, semantic, onClick) {
    const kind = rng.choice(['button', 'button', 'button', 'input', 'link']);
    let b;
    if (kind === 'input') b = el('input', { type: 'submit', value: words });
    else if (kind === 'link') b = el('a', { href: '#', role: 'button', class: 'fg-btn' }, words);
    else b = el('button', { type: 'submit' }, words);
    const id = named(rng, page.naming.id, semantic);
    if (id) b.id = page.prefix + id;
    b.addEventListener('click', function (ev) { ev.preventDefault(); if (ep && !ep.over) onClick(); });
    return b;
  }

  function miniForm(rng, page, spec, cls) {
    const f = el('form', { class: cls, novalidate: '' });
    if (page.naming.id !== 'absent') f.id = page.prefix + spec.id;
    const input = el('input', { type: spec.type, autocomplete: 'off' });
    if (cls === 'fg-search') input.setAttribute(rng() < 0.5 ? 'placeholder' : 'aria-label', spec.label);
    else { f.appendChild(el('div', {}, spec.title)); input.setAttribute('placeholder', spec.label); }
    f.appendChild(input);
    f.appendChild(submitControl(rng, page, spec.submit, spec.id + '-go', leavePage));
    f.addEventListener('submit', function (ev) { ev.preventDefault(); });
    return f;
  }

  function extras(rng, page, family, form, actions) {
    const nChecks = rng.int(0, 3);
    for (const text of rng.sample(family.checks || [], nChecks)) {
      const l = el('label', { class: 'fg-check' });
      const cb = el('input', { type: 'checkbox' });
      if (page.naming.id !== 'absent') cb.id = page.prefix + randomName(rng);
      if (rng() < 0.3) cb.checked = true;
      l.appendChild(cb);
      l.appendChild(document.createTextNode(' ' + text));
      form.insertBefore(l, actions);
    }
    for (const pair of rng.sample(EXTRA_BUTTONS, rng.int(0, 3))) {
      const b = el('button', { type: 'button' }, pair[0]);
      b.addEventListener('click', function () { if (pair[1] === 'clear' && ep && !ep.over) clearFields(); });
      if (rng() < 0.5) actions.appendChild(b); else actions.insertBefore(b, actions.firstChild);
    }
    const nLinks = rng.int(0, 4);
    if (nLinks > 0) {
      const links = el('div', { class: 'fg-links' });
      for (const text of rng.sample((family.links || []).concat(GENERIC_LINKS), nLinks)) {
        const a = el('a', { href: '#' }, text);
        a.addEventListener('click', function (ev) { ev.preventDefault(); });
        links.appendChild(a);
      }
      form.appendChild(links);
    }
  }

  /** Drop distractors (second form, links, site search, checkboxes) until the page fits its 320x420 box. */
  function trim(area, form) {
    const wrap = document.getElementById('wrap').getBoundingClientRect();
    const sticksOut = function () {
      for (const e of area.querySelectorAll('*')) {
        const r = e.getBoundingClientRect();
        if (r.height > 0 && (r.bottom > wrap.bottom - 1 || r.right > wrap.right - 1)) return true;
      }
      return false;
    };
    const spare = [area.querySelector('.fg-aside'), form.querySelector('.fg-links'), area.querySelector('.fg-search')]
      .concat(Array.from(form.querySelectorAll('.fg-check')));
    for (const e of spare) {
      if (!sticksOut()) return;
      if (e) e.remove();
    }
  }

  // ----------------------------------------------------------------- page --
  function entriesOf(rng, family, block) {
    const values = {};
    const entries = [];
    for (const f of family.fields) {
      const drawn = typeof f.make === 'function' ? f.make(rng, block, values) : F.make[f.make](rng, block);
      const v = typeof drawn === 'string' ? { value: drawn } : drawn;
      values[f.key] = v.value;
      const e = { spec: f, key: f.key, slot: f.key, value: v.value, accept: v.accept || [v.value], data: v.data,
        label: rng.choice(f.labels), ids: f.ids };
      entries.push(e);
      if (f.confirm && rng() < f.confirm.p) {
        entries.push({ spec: f, key: f.key, slot: f.key + '-confirm', value: v.value, accept: [v.value], follows: e,
          label: rng.choice(f.confirm.labels), ids: f.confirm.ids });
      }
    }
    return { entries: entries, values: values };
  }

  function order(rng, entries) {
    const main = entries.filter(function (e) { return !e.follows; });
    const shuffled = rng() < 0.5 ? main : rng.shuffle(main);
    const out = [];
    for (const e of shuffled) {
      out.push(e);
      for (const c of entries) if (c.follows === e) out.push(c);
    }
    return out;
  }

  function setup(family, rng, area) {
    const block = F.block();
    const drawn = entriesOf(rng, family, block);
    const page = {
      block: block, family: family,
      layout: rng.choice(LAYOUTS),
      naming: { id: rng.choice(NAMING), name: rng.choice(NAMING), cls: rng.choice(NAMING) },
      prefix: rng() < 0.3 ? rng.choice(['pg-', 'frm-', 'main-', 'f1-', 'site-', 'acct-']) : '',
      legends: [rng.choice(family.legends || ['Details']), rng.choice(['More', 'Other details', 'Optional', 'Next'])],
    };
    const pageMode = rng.choice(LABEL_MODES);
    ep = { entries: order(rng, drawn.entries), over: false, page: page };
    const shown = ep.entries.slice();
    // Boxes the instruction does not name (Phone, Company, ...) stay empty: distractors.
    for (const f of rng.sample(family.optional || [], rng.int(0, (family.maxOptional || 2) + 1))) {
      if (rng() < 0.5) continue;
      shown.splice(rng.int(0, shown.length + 1), 0, { spec: f, key: null, slot: null, label: rng.choice(f.labels), ids: f.ids });
    }
    const nodes = shown.map(function (e) {
      return fieldNodes(rng, page, e, rng() < 0.25 ? rng.choice(LABEL_MODES) : pageMode);
    });
    const form = el('form', { novalidate: '' });
    const fid = named(rng, page.naming.id, family.formId);
    if (fid) form.id = fid;
    const fcls = named(rng, page.naming.cls, family.formId + '-form');
    if (fcls) form.className = fcls;
    form.addEventListener('submit', function (ev) { ev.preventDefault(); });
    if (rng() < 0.75) form.appendChild(el(rng.choice(['div', 'h3']), { class: 'fg-title' }, rng.choice(family.titles)));
    form.appendChild(layOut(rng, page, shown, nodes));
    const actions = el('div', { class: 'fg-actions' });
    ep.submit = submitControl(rng, page, rng.choice(family.submits), family.submitId, function () {
      ep.over = true;
      if (family.beforeFinish) family.beforeFinish(ep);
      QWEB.finish();
    });
    ep.submit.setAttribute('data-fg', 'submit');
    actions.appendChild(ep.submit);
    form.appendChild(actions);
    extras(rng, page, family, form, actions);
    if (rng() < 0.4) area.appendChild(miniForm(rng, page, { id: 'sitesearch', type: rng.choice(['search', 'text']),
      label: rng.choice(['Search', 'Search the site', 'Search...']), submit: rng.choice(['Go', 'Search']) }, 'fg-search'));
    const aside = rng() < 0.4 ? miniForm(rng, page, rng.choice(ASIDES), 'fg-aside') : null;
    if (aside && rng() < 0.35) area.appendChild(aside);
    area.appendChild(form);
    if (aside && !aside.parentNode) area.appendChild(aside);
    trim(area, form);
    return { fields: family.fields.map(function (f) { return [f.key, drawn.values[f.key]]; }),
      utterance: family.utterance(drawn.values, rng) };
  }

  /** The task of the families ``pick(rng)`` draws from, one per episode (one family: its own task). */
  function familyTask(pick) {
    return {
      setup: function (rng, area, options, seed) { F.begin(seed); return setup(pick(rng), rng, area); },
      goal: function () {
        return ep.entries.map(function (e) {
          return { selector: '[data-fg="' + e.slot + '"]', check: 'value', equals: e.accept.slice(), field: e.key, name: e.slot };
        });
      },
      oracleStep: function (i) {
        const e = ep.entries[i];
        const w = F.widgets && F.widgets[e.spec.kind];
        return w ? w.oracle(e) : { kind: 'type', element: e.control, field: e.key };
      },
      oracleFinish: function () { return { kind: 'click', element: ep.submit }; },
    };
  }

  F.families = {};
  /** Register a family and make it the page's task (see the header for what a family declares). */
  F.defineFamily = function (family) {
    F.families[family.formId] = family;
    QWEB.defineTask(familyTask(function () { return family; }));
  };
  /** Make the page's task a mixture: each episode draws one of the named registered families. */
  F.defineMixture = function (names) {
    const chosen = names.map(function (n) {
      if (!F.families[n]) throw new Error('form mixture: no family ' + JSON.stringify(n) + ' was loaded');
      return F.families[n];
    });
    QWEB.defineTask(familyTask(function (rng) { return rng.choice(chosen); }));
  };
  F.episode = function () { return ep; };
  F.el = el;
})();
