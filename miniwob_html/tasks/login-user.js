// login-user: 'Enter the username "<username>" and the password "<password>" into the
// text fields and press login.'
// A Username text box, a Password box and a Login button. `username` is drawn from
// QWEB_USERNAMES, `password` is a random string of 3-6 letters and digits. Success
// iff both boxes hold exactly their values when Login is clicked (Login ends it).
(function () {
  const CHARS = 'abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789';
  function row(id, label, type) {
    const d = document.createElement('div');
    d.style.margin = '2px 0 5px 0';
    const l = document.createElement('label');
    l.htmlFor = id;
    l.textContent = label;
    l.style.display = 'block';
    const input = document.createElement('input');
    input.type = type;
    input.id = id;
    input.autocomplete = 'off';
    d.appendChild(l);
    d.appendChild(input);
    return d;
  }
  QWEB.defineTask({
    setup: function (rng, area) {
      const user = rng.choice(window.QWEB_USERNAMES);
      let pw = '';
      const n = rng.int(3, 7);
      for (let i = 0; i < n; i++) pw += CHARS.charAt(rng.int(0, CHARS.length));
      const box = document.createElement('div');
      box.style.cssText = 'margin:' + rng.int(0, 35) + 'px 0 0 ' + rng.int(0, 24) + 'px;';
      box.appendChild(row('username', 'Username', 'text'));
      box.appendChild(row('password', 'Password', 'password'));
      const sub = document.createElement('button');
      sub.id = 'subbtn';
      sub.textContent = 'Login';
      sub.addEventListener('click', function () { QWEB.finish(); });
      box.appendChild(sub);
      area.appendChild(box);
      return {
        fields: [['username', user], ['password', pw]],
        utterance: 'Enter the username "' + user + '" and the password "' + pw + '" into the text fields and press login.',
      };
    },
    goal: function () {
      return [
        { selector: '#username', check: 'value', equals: QWEB.fieldValue('username'), field: 'username' },
        { selector: '#password', check: 'value', equals: QWEB.fieldValue('password'), field: 'password' },
      ];
    },
    oracleStep: function (i, item) { return { kind: 'type', element: document.querySelector(item.selector), field: item.field }; },
    oracleFinish: function () { return { kind: 'click', element: document.getElementById('subbtn') }; },
  });
})();
