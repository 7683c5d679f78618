// Form families, part 3: the widgets of the flight-search family, an airport autocomplete
// and a departure-date control, for form-common.js (QWEB_FORMS.widgets[kind]).
//
// autocomplete: a text box whose menu lists up to 6 airports matching the typed text (exact
//   city or code first, then city prefix, then anywhere in the label). The menu's label format
//   varies per page ("City, Region (CODE)", "City (CODE)", "CODE - City"). A strict page
//   accepts only a chosen menu entry; a lenient one also the exact city or code typed. Menus
//   list only airports the page's seed block may show (training ones, plus the block's own).
// date: a date in January-March 2026, MM/DD/YYYY, either typed into a text box or picked
//   from a pop-up calendar (a read-only box; the calendar opens on January 2026 with previous
//   and next month buttons, day buttons with or without a full-date aria-label).
// Each widget: create(rng, page, entry, el) -> {control, holder}, oracle(entry), clear(entry).
(function () {
  'use strict';
  const F = window.QWEB_FORMS;
  const MENU_SIZE = 6;
  const YEAR = 2026;
  const MONTHS = ['January', 'February', 'March'];
  const MONTH_DAYS = [31, 28, 31];
  const pad2 = function (n) { return (n < 10 ? '0' : '') + n; };
  const dateText = function (m, d) { return pad2(m + 1) + '/' + pad2(d) + '/' + YEAR; };
  const FORMATS = [
    function (a) { return a.city + ', ' + a.region + ' (' + a.code + ')'; },
    function (a) { return a.city + ' (' + a.code + ')'; },
    function (a) { return a.code + ' - ' + a.city; },
  ];

  function hide(p) { p.hidden = true; }
  function popups() { const e = F.episode(); return e ? e.page.popups || [] : []; }
  function closeAll(except) { for (const p of popups()) if (p.panel !== except) hide(p.panel); }

  // A click outside a widget closes its pop-up (registered once per page, not per episode).
  document.addEventListener('click', function (ev) {
    for (const p of popups()) if (!p.panel.hidden && !p.holder.contains(ev.target)) hide(p.panel);
  });

  /** Keep an open pop-up inside the page: shift it left, or open it upwards, when it would stick out. */
  function fit(panel) {
    panel.style.left = '0px';
    panel.style.top = '';
    panel.style.bottom = '';
    const wrap = document.getElementById('wrap').getBoundingClientRect();
    const r = panel.getBoundingClientRect();
    if (r.right > wrap.right - 2) panel.style.left = Math.round(wrap.right - 2 - r.right) + 'px';
    if (r.bottom > wrap.bottom - 2 && r.top - r.height - 20 > wrap.top) { panel.style.top = 'auto'; panel.style.bottom = '19px'; }
  }

  function pageChoice(page, key, rng, xs) {
    if (page[key] === undefined) page[key] = rng.choice(xs);
    return page[key];
  }

  function matches(page, text) {
    const q = QWEB.normalise(text).toLowerCase();
    if (!q) return [];
    const ranked = [];
    for (const a of page.airports) {
      const city = a.city.toLowerCase();
      let rank;
      if (city === q || a.code.toLowerCase() === q) rank = 0;
      else if (city.startsWith(q)) rank = 1;
      else if (page.format(a).toLowerCase().includes(q)) rank = 2;
      else continue;
      ranked.push([rank, a]);
    }
    ranked.sort(function (x, y) { return x[0] - y[0] || (x[1].city < y[1].city ? -1 : 1); });
    return ranked.slice(0, MENU_SIZE).map(function (r) { return r[1]; });
  }

  const autocomplete = {
    create: function (rng, page, entry, el) {
      page.format = pageChoice(page, 'formatChoice', rng, FORMATS);
      page.strict = pageChoice(page, 'strictChoice', rng, [true, false]);
      if (!page.airports) {
        const own = F.pool('airport', F.airports, page.block, function (a) { return a.code; });
        page.airports = page.block === 'training' ? own
          : F.pool('airport', F.airports, 'training', function (a) { return a.code; }).concat(own);
      }
      const holder = el('div', { class: 'fg-widget' });
      const input = el('input', { type: 'text', autocomplete: 'off', role: 'combobox' });
      const menu = el('ul', { class: 'fg-menu', role: 'listbox' });
      hide(menu);
      holder.appendChild(input);
      holder.appendChild(menu);
      input.addEventListener('input', function () {
        closeAll(menu);
        menu.textContent = '';
        for (const a of matches(page, input.value)) {
          const li = el('li', { role: 'option' }, page.format(a));
          li.addEventListener('click', function () { input.value = page.format(a); hide(menu); });
          menu.appendChild(li);
        }
        menu.hidden = menu.children.length === 0;
        if (!menu.hidden) fit(menu);
      });
      (page.popups = page.popups || []).push({ panel: menu, holder: holder });
      entry.menu = menu;
      const label = page.format(entry.data);
      entry.accept = page.strict ? [label] : [label, entry.value];
      return { control: input, holder: holder };
    },
    oracle: function (entry) {
      if (!entry.menu.hidden) {
        for (const li of entry.menu.children) if (li.textContent === entry.accept[0]) return { kind: 'click', element: li };
      }
      return { kind: 'type', element: entry.control, field: entry.key };
    },
    clear: function (entry) { entry.control.value = ''; hide(entry.menu); },
  };

  function calendar(rng, entry, input, el) {
    const cal = el('div', { class: 'fg-cal' });
    hide(cal);
    const head = el('div', { class: 'fg-cal-head' });
    const prev = el('button', { type: 'button', 'aria-label': 'Previous month' }, '<');
    const title = el('span', {}, '');
    const next = el('button', { type: 'button', 'aria-label': 'Next month' }, '>');
    head.appendChild(prev);
    head.appendChild(title);
    head.appendChild(next);
    const grid = el('div', { class: 'fg-cal-days' });
    cal.appendChild(head);
    cal.appendChild(grid);
    const weekdays = rng() < 0.5;
    const fullLabels = rng() < 0.5;
    const state = { month: 0, cal: cal, prev: prev, next: next, grid: grid };
    function draw() {
      title.textContent = MONTHS[state.month] + ' ' + YEAR;
      prev.disabled = state.month === 0;
      next.disabled = state.month === MONTHS.length - 1;
      grid.textContent = '';
      if (weekdays) for (const d of ['Su', 'Mo', 'Tu', 'We', 'Th', 'Fr', 'Sa']) grid.appendChild(el('span', {}, d));
      const first = new Date(YEAR, state.month, 1).getDay();
      for (let day = 1; day <= MONTH_DAYS[state.month]; day++) {
        const text = dateText(state.month, day);
        const b = el('button', { type: 'button', 'data-day': String(day), 'aria-label': fullLabels ? text : null }, String(day));
        if (day === 1) b.style.gridColumnStart = String(first + 1);
        if (input.value === text) b.classList.add('chosen');
        b.addEventListener('click', function () { input.value = text; hide(cal); });
        grid.appendChild(b);
      }
    }
    prev.addEventListener('click', function () { if (state.month > 0) { state.month--; draw(); } });
    next.addEventListener('click', function () { if (state.month < MONTHS.length - 1) { state.month++; draw(); } });
    input.addEventListener('click', function () {
      closeAll(cal);
      if (cal.hidden) { state.month = 0; draw(); cal.hidden = false; fit(cal); }
    });
    return state;
  }

  const date = {
    create: function (rng, page, entry, el) {
      const widget = pageChoice(page, 'dateWidget', rng, ['calendar', 'calendar', 'text']);
      const input = el('input', { type: 'text', autocomplete: 'off' });
      entry.calendar = null;
      if (widget === 'text') {
        if (rng() < 0.6) input.setAttribute('placeholder', rng.choice(['MM/DD/YYYY', 'mm/dd/yyyy']));
        return { control: input, holder: input, noPlaceholder: input.hasAttribute('placeholder') };
      }
      input.readOnly = true;
      const holder = el('div', { class: 'fg-widget' });
      holder.appendChild(input);
      entry.calendar = calendar(rng, entry, input, el);
      holder.appendChild(entry.calendar.cal);
      (page.popups = page.popups || []).push({ panel: entry.calendar.cal, holder: holder });
      return { control: input, holder: holder };
    },
    oracle: function (entry) {
      const c = entry.calendar;
      if (!c) return { kind: 'type', element: entry.control, field: entry.key };
      if (c.cal.hidden) return { kind: 'click', element: entry.control };
      if (c.month < entry.data.month) return { kind: 'click', element: c.next };
      if (c.month > entry.data.month) return { kind: 'click', element: c.prev };
      return { kind: 'click', element: c.grid.querySelector('button[data-day="' + entry.data.day + '"]') };
    },
    clear: function (entry) { entry.control.value = ''; if (entry.calendar) hide(entry.calendar.cal); },
  };

  /** A departure date of the block: {value: 'MM/DD/YYYY', data: {month, day}}. */
  function drawDate(rng, block) {
    const value = F.keep(rng, block, function (r) {
      const m = r.int(0, MONTHS.length);
      return dateText(m, r.int(1, MONTH_DAYS[m] + 1));
    });
    return { value: value, data: { month: Number(value.slice(0, 2)) - 1, day: Number(value.slice(3, 5)) } };
  }

  F.widgets = { autocomplete: autocomplete, date: date };
  F.drawDate = drawDate;
})();
