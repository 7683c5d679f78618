// enter-password: 'Enter the password "<password>" into both text fields and press Submit.'
// Two password boxes ("Password" and "Verify password") and a Submit button.
// `password` is a random string of 3-6 letters and digits. Success iff both boxes
// hold exactly `password` when Submit is clicked (Submit ends the episode).
(function () {
  const CHARS = 'abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789';
  function row(id, label) {
    const d = document.createElement('div');
    d.style.margin = '2px 0 5px 0';
    const l = document.createElement('label');
    l.htmlFor = id;
    l.textContent = label;
    l.style.display = 'block';
    const input = document.createElement('input');
    input.type = 'password';
    input.id = id;
    input.autocomplete = 'off';
    d.appendChild(l);
    d.appendChild(input);
    return d;
  }
  QWEB.defineTask({
    setup: function (rng, area) {
      let pw = '';
      const n = rng.int(3, 7);
      for (let i = 0; i < n; i++) pw += CHARS.charAt(rng.int(0, CHARS.length));
      const box = document.createElement('div');
      box.style.cssText = 'margin:' + rng.int(0, 35) + 'px 0 0 ' + rng.int(0, 24) + 'px;';
      box.appendChild(row('password', 'Password'));
      box.appendChild(row('verify', 'Verify password'));
      const sub = document.createElement('button');
      sub.id = 'subbtn';
      sub.textContent = 'Submit';
      sub.addEventListener('click', function () { QWEB.finish(); });
      box.appendChild(sub);
      area.appendChild(box);
      return { fields: [['password', pw]], utterance: 'Enter the password "' + pw + '" into both text fields and press Submit.' };
    },
    goal: function () {
      const pw = QWEB.fieldValue('password');
      return [
        { selector: '#password', check: 'value', equals: pw, field: 'password' },
        { selector: '#verify', check: 'value', equals: pw, field: 'password' },
      ];
    },
    oracleStep: function (i, item) { return { kind: 'type', element: document.querySelector(item.selector), field: 'password' }; },
    oracleFinish: function () { return { kind: 'click', element: document.getElementById('subbtn') }; },
  });
})();
