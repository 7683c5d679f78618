// A small sign-in task shared by globals.html and tampered-globals.html. It keeps its own
// references to the DOM functions it calls, so tamper-globals.js (loaded after it) breaks
// nothing the task itself needs: whatever goes wrong after is the environment's fault.
(function () {
  'use strict';
  const uncurry = Function.prototype.bind.bind(Function.prototype.call);
  const byId = uncurry(Document.prototype.getElementById);
  const query = uncurry(Document.prototype.querySelector);
  const listen = uncurry(EventTarget.prototype.addEventListener);
  QWEB.defineTask({
    setup: function (rng, area) {
      const user = rng.choice(['ada', 'grace', 'alan']);
      area.innerHTML = '<p class="hint">Sign in  as   <b>' + user + '</b></p>' +
        '<label>User <input id="user" type="text" name="user" title="the user name"></label>' +
        '<label>Remember <input id="keep" type="checkbox"></label>' +
        '<select id="role"><option value="r">reader</option><option value="w">writer</option></select>' +
        '<button id="go" class="primary  big">Sign in</button>';
      listen(byId(document, 'go'), 'click', function () { QWEB.finish(); });
      return { fields: [['user', user], ['role', 'writer']], utterance: 'Sign in as ' + user + ' with role writer.' };
    },
    goal: function () {
      return [
        { selector: '#user', check: 'value', equals: QWEB.fieldValue('user'), field: 'user' },
        { selector: '#role', check: 'value', equals: 'w', field: 'role' },
        { selector: '#keep', check: 'checked', equals: true, name: 'keep' },
      ];
    },
    oracleStep: function (i, item) {
      const el = query(document, item.selector);
      if (item.check === 'checked') return { kind: 'click', element: el };
      return { kind: 'type', element: el, field: item.field };
    },
    oracleFinish: function () { return { kind: 'click', element: byId(document, 'go') }; },
  });
})();
