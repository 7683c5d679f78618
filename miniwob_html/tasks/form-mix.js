// form-mix: the form filler's training task. Each episode draws one of five form families
// (login, sign-up, contact, search, flight search; see form-common.js), each page varied as its
// family's own task varies it. Address/checkout (form-checkout) is left out: it is the family
// a checkpoint trained here has never seen.
(function () {
  QWEB_FORMS.defineMixture(['login', 'signup', 'contact', 'search', 'flights']);
})();
