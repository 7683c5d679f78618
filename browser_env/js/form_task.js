// qweb user-form task: turns a form spec (window.__qwebFormSpec, set just before this
// script) into a task of the page runtime. The page is the user's own HTML; the runtime
// never clears it (keepPage) and the environment reloads it for every episode.
(function () {
  'use strict';
  if (window.top !== window || !window.QWEB || !window.__qwebFormSpec) return;
  const spec = window.__qwebFormSpec;
  let instruction = null;

  function find(selector) {
    const el = document.querySelector(selector);
    if (!el) throw new Error('form spec selector ' + JSON.stringify(selector) + ' matches nothing in the page');
    return el;
  }

  // The submit element ends the episode; a real form submission would navigate away.
  document.addEventListener('submit', function (ev) { ev.preventDefault(); QWEB.finish(); }, true);
  document.addEventListener('click', function (ev) {
    const submit = document.querySelector(spec.submit);
    if (submit && ev.target && (ev.target === submit || submit.contains(ev.target))) {
      ev.preventDefault();
      QWEB.finish();
    }
  }, false);

  QWEB.defineTask({
    keepPage: true,
    setup: function (rng) {
      instruction = spec.instructions[Math.floor(rng() * spec.instructions.length)];
      find(spec.submit);
      for (const g of spec.goal) find(g.selector);
      return { fields: instruction.fields, utterance: instruction.utterance };
    },
    goal: function () {
      return spec.goal.map(function (g) {
        const item = Object.assign({}, g);
        if (item.equals === undefined && item.field) item.equals = QWEB.fieldValue(item.field);
        return item;
      });
    },
    oracleStep: function (i, item) {
      const el = find(item.selector);
      if (item.check === 'value' && item.field) return { kind: 'type', element: el, field: item.field };
      if (item.check === 'checked' || item.check === 'clicked') return { kind: 'click', element: el };
      return null;
    },
    oracleFinish: function () { return { kind: 'click', element: find(spec.submit) }; },
  });
})();
