// form-search: a procedurally varied product search form (form family "search", see
// form-common.js). Instruction: query (typed), category (an option of a <select>, chosen by
// typing its text). Success iff the main form's submit is clicked while the query box holds
// query and the select shows category.
(function () {
  const q = function (s) { return '"' + s + '"'; };
  QWEB_FORMS.defineFamily({
    formId: 'search', submitId: 'search-button', legends: ['Search', 'Find', 'Filters'],
    fields: [
      { key: 'query', kind: 'input', types: ['search', 'text'], make: 'query',
        labels: ['Search', 'Search for', 'Keywords', 'What are you looking for?', 'Find', 'Product'],
        ids: ['q', 'query', 'search', 'keywords', 'search-term'], hints: ['e.g. red lamp', 'Product name'] },
      { key: 'category', kind: 'select', make: 'category', list: QWEB_FORMS.words.category,
        labels: ['Category', 'Department', 'In', 'Section', 'Search in'],
        ids: ['category', 'cat', 'dept', 'department'],
        anyOption: ['All categories', 'All departments', 'Any', 'Everything'] },
    ],
    titles: ['Search the shop', 'Find products', 'Product search', 'Search', 'Shop search'],
    submits: ['Search', 'Find', 'Go', 'Search now', 'Show results', 'Look up'],
    checks: ['In stock only', 'Free delivery', 'Include used items'],
    links: ['Advanced search', 'Browse all', 'Deals of the day'],
    utterance: function (v, rng) {
      return rng.choice([
        'Search for ' + q(v.query) + ' in the category ' + q(v.category) + '.',
        'Find ' + q(v.query) + ' under ' + q(v.category) + '.',
      ]);
    },
  });
})();
