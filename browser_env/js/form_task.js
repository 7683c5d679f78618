// qweb user-form task: turns a form spec (window.__qwebFormSpec, set just before this
// script) into a task of the page runtime. The page is the user's own HTML; the runtime
// never clears it (keepPage) and the environment reloads it for every episode.
// Like the driver, it keeps its own references to the built-ins it calls: the page's
// scripts run after it and may replace them.
(function () {
  'use strict';
  if (window.top !== window || !window.QWEB || !window.__qwebFormSpec) return;
  const uncurry = Function.prototype.bind.bind(Function.prototype.call);
  const querySelector = uncurry(Document.prototype.querySelector);
  const addListener = uncurry(EventTarget.prototype.addEventListener);
  const preventDefault = uncurry(Event.prototype.preventDefault);
  const contains = uncurry(Node.prototype.contains);
  const stringify = JSON.stringify;
  const assign = Object.assign;
  const ErrorCtor = Error;
  const floor = Math.floor;
  const QWEB = window.QWEB;
  const spec = window.__qwebFormSpec;
  let instruction = null;

  function find(selector) {
    const el = querySelector(document, selector);
    if (!el) throw new ErrorCtor('form spec selector ' + stringify(selector) + ' matches nothing in the page');
    return el;
  }

  // The submit element ends the episode; a real form submission would navigate away.
  addListener(document, 'submit', function (ev) { preventDefault(ev); QWEB.finish(); }, true);
  addListener(document, 'click', function (ev) {
    if (!spec.submit) return;   // qweb fill without --submit: a form submission or the step limit ends it
    const submit = querySelector(document, spec.submit);
    if (submit && ev.target && (ev.target === submit || contains(submit, ev.target))) {
      preventDefault(ev);
      QWEB.finish();
    }
  }, false);

  QWEB.defineTask({
    keepPage: true,
    setup: function (rng) {
      instruction = spec.instructions[floor(rng() * spec.instructions.length)];
      if (spec.submit) find(spec.submit);
      for (let i = 0; i < spec.goal.length; i++) find(spec.goal[i].selector);
      return { fields: instruction.fields, utterance: instruction.utterance };
    },
    goal: function () {
      const items = [];
      for (let i = 0; i < spec.goal.length; i++) {
        const item = assign({}, spec.goal[i]);
        if (item.equals === undefined && item.field) item.equals = QWEB.fieldValue(item.field);
        items[i] = item;
      }
      return items;
    },
    oracleStep: function (i, item) {
      const el = find(item.selector);
      if (item.check === 'value' && item.field) return { kind: 'type', element: el, field: item.field };
      if (item.check === 'checked' || item.check === 'clicked') return { kind: 'click', element: el };
      return null;
    },
    oracleFinish: function () { return spec.submit ? { kind: 'click', element: find(spec.submit) } : null; },
  });
})();
