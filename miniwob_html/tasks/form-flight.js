// form-flight: a procedurally varied flight search (form family "flight search", see
// form-common.js and form-widgets.js). Instruction: from, to (an airport's city or IATA code,
// even odds), date (MM/DD/YYYY, January-March 2026). From and To are autocompletes; the date
// is typed or picked from a calendar. Success iff the main form's submit is clicked while
// From and To name their airports (the chosen menu entry; on lenient pages also exactly the
// name typed) and the date box holds the date.
(function () {
  const F = QWEB_FORMS;
  function airport(rng, block, values, other) {
    for (;;) {
      const a = F.make.airport(rng, block);
      if (other && values[other] !== undefined && (values[other] === a.city || values[other] === a.code)) continue;
      return { value: rng() < 0.5 ? a.city : a.code, data: a };
    }
  }
  QWEB_FORMS.defineFamily({
    formId: 'flights', submitId: 'search-flights', legends: ['Trip', 'Where and when', 'Flight'],
    fields: [
      { key: 'from', kind: 'autocomplete', make: function (rng, b, v) { return airport(rng, b, v, null); },
        labels: ['From', 'Origin', 'Leaving from', 'Flying from', 'Departure city', 'Depart from'],
        ids: ['from', 'origin', 'flight-from', 'depart-city', 'src'], hints: ['City or airport'] },
      { key: 'to', kind: 'autocomplete', make: function (rng, b, v) { return airport(rng, b, v, 'from'); },
        labels: ['To', 'Destination', 'Going to', 'Flying to', 'Arrival city', 'Arrive at'],
        ids: ['to', 'destination', 'flight-to', 'arrive-city', 'dst'], hints: ['City or airport'] },
      { key: 'date', kind: 'date', make: function (rng, b) { return F.drawDate(rng, b); },
        labels: ['Date', 'Departure date', 'Depart', 'Travel date', 'When', 'Departing on'],
        ids: ['date', 'depart-date', 'departure', 'travel-date', 'when'], hints: ['Pick a date'] },
    ],
    titles: ['Find flights', 'Book a flight', 'Search flights', 'Where to?', 'Flight search'],
    submits: ['Search', 'Search flights', 'Find flights', 'Go', 'Show flights', "Let's go"],
    checks: ['Flexible dates', 'Direct flights only', 'Add a hotel'],
    links: ['Hotels', 'Car hire', 'Manage booking', 'Flight status'],
    utterance: function (v, rng) {
      return rng.choice([
        'Book the flight from ' + v.from + ' to ' + v.to + ' on ' + v.date + '.',
        'Search flights from ' + v.from + ' to ' + v.to + ' departing ' + v.date + '.',
      ]);
    },
  });
})();
