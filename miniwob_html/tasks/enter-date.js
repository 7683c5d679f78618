// enter-date: a plain text box for a date (placeholder mm/dd/yyyy) and Submit.
// Instruction: 'Enter <date> as the date and hit submit.'
// Field `date`: a date written mm/dd/yyyy, uniform over 2010-01-01 .. 2029-12-31.
// Success iff Submit is clicked while the box holds exactly that string.
(function () {
  const style = document.createElement('style');
  style.textContent = '#form { margin: 8px 4px; } #form label { display: block; margin-bottom: 3px; }' +
    ' #datebox { width: 90px; } #subbtn { display: block; margin-top: 8px; }';
  document.head.appendChild(style);

  const FIRST = Date.UTC(2010, 0, 1);
  const DAYS = 7305; // 2010-01-01 .. 2029-12-31
  const pad = function (n) { return (n < 10 ? '0' : '') + n; };

  QWEB.defineTask({
    setup: function (rng, area) {
      const d = new Date(FIRST + rng.int(0, DAYS) * 86400000);
      const date = pad(d.getUTCMonth() + 1) + '/' + pad(d.getUTCDate()) + '/' + d.getUTCFullYear();
      area.innerHTML = '<div id="form"><label for="datebox">Date:</label>' +
        '<input type="text" id="datebox" placeholder="mm/dd/yyyy" autocomplete="off">' +
        '<button id="subbtn">Submit</button></div>';
      const form = document.getElementById('form');
      form.style.marginTop = rng.int(4, 50) + 'px';
      form.style.marginLeft = rng.int(2, 40) + 'px';
      document.getElementById('subbtn').addEventListener('click', function () { QWEB.finish(); });
      return { fields: [['date', date]], utterance: 'Enter ' + date + ' as the date and hit submit.' };
    },
    goal: function () {
      return [{ selector: '#datebox', check: 'value', equals: QWEB.fieldValue('date'), field: 'date' }];
    },
    oracleStep: function () { return { kind: 'type', element: document.getElementById('datebox'), field: 'date' }; },
    oracleFinish: function () { return { kind: 'click', element: document.getElementById('subbtn') }; },
  });
})();
