// book-flight-form: the initial form of a flight booking site (paper section 6.1).
// From and To are text inputs with an airport autocomplete menu, the departure
// date is a read-only input set through a one-month calendar, Search ends the
// episode. Instruction: from, to (city or code), date (MM/DD/YYYY). A box counts as
// filled when it holds the airport's menu label or exactly the instruction's name for it.
(function () {
  const AIRPORTS = (window.QWEB_AIRPORTS || []).map(function (a) {
    return { code: a[0], city: a[1], region: a[2], label: a[1] + ', ' + a[2] + ' (' + a[0] + ')' };
  });
  const YEAR = 2026, MONTH = 1, DAYS = 31, TODAY = 15;   // January 2026 (the runtime's clock)
  const MONTH_NAMES = ['January', 'February', 'March', 'April', 'May', 'June', 'July', 'August',
    'September', 'October', 'November', 'December'];
  const MENU_SIZE = 8;
  let ui = null;   // this episode's elements

  const pad2 = function (n) { return (n < 10 ? '0' : '') + n; };
  const dateText = function (day) { return pad2(MONTH) + '/' + pad2(day) + '/' + YEAR; };
  const isOpen = function (el) { return el.classList.contains('open'); };

  /** Airports whose label contains the text: exact city or code first, then city prefix. */
  function matches(text) {
    const q = QWEB.normalise(text).toLowerCase();
    if (!q) return [];
    const ranked = [];
    for (const a of AIRPORTS) {
      const city = a.city.toLowerCase();
      let rank;
      if (city === q || a.code.toLowerCase() === q) rank = 0;
      else if (city.startsWith(q)) rank = 1;
      else if (a.label.toLowerCase().includes(q)) rank = 2;
      else continue;
      ranked.push([rank, a]);
    }
    ranked.sort(function (x, y) { return x[0] - y[0] || (x[1].label < y[1].label ? -1 : 1); });
    return ranked.slice(0, MENU_SIZE).map(function (r) { return r[1]; });
  }

  function closeAll(except) {
    for (const p of [ui.fromMenu, ui.toMenu, ui.calendar]) if (p !== except) p.classList.remove('open');
  }

  function showMenu(input, menu) {
    closeAll(menu);
    menu.textContent = '';
    for (const a of matches(input.value)) {
      const li = document.createElement('li');
      li.textContent = a.label;
      li.addEventListener('click', function () {
        input.value = a.label;
        menu.classList.remove('open');
      });
      menu.appendChild(li);
    }
    menu.classList.toggle('open', menu.children.length > 0);
  }

  function buildCalendar(cal, dateInput) {
    const title = document.createElement('div');
    title.className = 'cal-title';
    title.textContent = MONTH_NAMES[MONTH - 1] + ' ' + YEAR;
    const week = document.createElement('div');
    week.className = 'cal-week';
    for (const d of ['Su', 'Mo', 'Tu', 'We', 'Th', 'Fr', 'Sa']) {
      const s = document.createElement('span');
      s.textContent = d;
      week.appendChild(s);
    }
    const grid = document.createElement('div');
    grid.className = 'cal-days';
    const first = new Date(YEAR, MONTH - 1, 1).getDay();
    for (let day = 1; day <= DAYS; day++) {
      const b = document.createElement('button');
      b.type = 'button';
      b.textContent = String(day);
      b.setAttribute('data-day', String(day));
      // Date pickers name each day cell in full for screen readers.
      b.setAttribute('aria-label', dateText(day));
      if (day === 1) b.style.gridColumnStart = String(first + 1);
      if (day === TODAY) b.classList.add('today');
      b.addEventListener('click', function () {
        dateInput.value = dateText(day);
        for (const other of grid.children) other.classList.toggle('chosen', other === b);
        cal.classList.remove('open');
      });
      grid.appendChild(b);
    }
    cal.appendChild(title);
    cal.appendChild(week);
    cal.appendChild(grid);
  }

  // A click outside a field closes its menu or calendar (registered once per page).
  document.addEventListener('click', function (ev) {
    if (!ui || !ui.area.isConnected) return;
    for (const p of [ui.fromMenu, ui.toMenu, ui.calendar]) {
      if (isOpen(p) && !p.parentNode.contains(ev.target)) p.classList.remove('open');
    }
  });

  function field(form, id, label, placeholder) {
    const box = document.createElement('div');
    box.className = 'field';
    const lab = document.createElement('label');
    lab.htmlFor = id;
    lab.textContent = label;
    const input = document.createElement('input');
    input.type = 'text';
    input.id = id;
    input.placeholder = placeholder;
    input.autocomplete = 'off';
    box.appendChild(lab);
    box.appendChild(input);
    form.appendChild(box);
    return { box: box, input: input };
  }

  function popup(box, tag, id, cls) {
    const el = document.createElement(tag);
    el.id = id;
    el.className = cls;
    box.appendChild(el);
    return el;
  }

  QWEB.defineTask({
    setup: function (rng, area) {
      if (AIRPORTS.length < 2) throw new Error('airport list missing (../data/airports.js)');
      const pair = rng.sample(AIRPORTS, 2);
      const day = rng.int(1, DAYS + 1);
      const form = document.createElement('div');
      form.id = 'form';
      const h = document.createElement('h2');
      h.textContent = 'Book Your One-Way Flight';
      form.appendChild(h);
      const from = field(form, 'flight-from', 'From', 'City or airport');
      const to = field(form, 'flight-to', 'To', 'City or airport');
      const dep = field(form, 'datepicker', 'Departure Date', 'MM/DD/YYYY');
      dep.input.readOnly = true;
      const actions = document.createElement('div');
      actions.className = 'actions';
      const search = document.createElement('button');
      search.id = 'search';
      search.type = 'button';
      search.textContent = 'Search';
      actions.appendChild(search);
      form.appendChild(actions);
      area.appendChild(form);
      ui = {
        area: area, from: from.input, to: to.input, date: dep.input, search: search,
        fromMenu: popup(from.box, 'ul', 'flight-from-menu', 'menu'),
        toMenu: popup(to.box, 'ul', 'flight-to-menu', 'menu'),
        calendar: popup(dep.box, 'div', 'calendar', 'calendar'),
        want: { from: pair[0], to: pair[1], day: day, names: null },
      };
      buildCalendar(ui.calendar, dep.input);
      from.input.addEventListener('input', function () { showMenu(from.input, ui.fromMenu); });
      to.input.addEventListener('input', function () { showMenu(to.input, ui.toMenu); });
      dep.input.addEventListener('click', function () { closeAll(ui.calendar); ui.calendar.classList.add('open'); });
      search.addEventListener('click', function () { closeAll(null); QWEB.finish(); });
      const date = dateText(day);
      // Travellers name an airport by its city or by its code, as search boxes allow.
      const names = pair.map(function (a) { return rng() < 0.5 ? a.city : a.code; });
      ui.want.names = names;
      return {
        fields: [['from', names[0]], ['to', names[1]], ['date', date]],
        utterance: 'Book the flight from ' + names[0] + ' to ' + names[1] + ' on ' + date + '.',
      };
    },

    goal: function () {
      return [
        // The site resolves a box that holds the airport's menu label, or exactly the name
        // the traveller used for it (its city or code), as booking sites do on Search.
        { selector: '#flight-from', check: 'value', equals: [ui.want.from.label, ui.want.names[0]], field: 'from',
          name: 'from' },
        { selector: '#flight-to', check: 'value', equals: [ui.want.to.label, ui.want.names[1]], field: 'to',
          name: 'to' },
        { selector: '#datepicker', check: 'value', equals: dateText(ui.want.day), field: 'date', name: 'date' },
      ];
    },

    // From any page state: pick the entry if the field's menu shows it, else type
    // the name (which already fills the box); open the calendar unless it is open,
    // then click the day.
    oracleStep: function (i, item) {
      if (i === 0 || i === 1) {
        const input = i === 0 ? ui.from : ui.to;
        const menu = i === 0 ? ui.fromMenu : ui.toMenu;
        if (isOpen(menu)) {
          for (const li of menu.children) if (li.textContent === item.equals[0]) return { kind: 'click', element: li };
        }
        return { kind: 'type', element: input, field: i === 0 ? 'from' : 'to' };
      }
      if (i === 2) {
        if (isOpen(ui.calendar)) {
          const b = ui.calendar.querySelector('button[data-day="' + ui.want.day + '"]');
          if (b) return { kind: 'click', element: b };
        }
        return { kind: 'click', element: ui.date };
      }
      return null;
    },

    oracleFinish: function () { return { kind: 'click', element: ui.search }; },
  });
})();
