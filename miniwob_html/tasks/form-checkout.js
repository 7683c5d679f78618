// form-checkout: a procedurally varied shipping-address form (form family "address /
// checkout", see form-common.js). Instruction: name, street, city, zip. Success iff the main
// form's submit is clicked while the four boxes hold their values.
(function () {
  const q = function (s) { return '"' + s + '"'; };
  QWEB_FORMS.defineFamily({
    formId: 'address', submitId: 'continue', legends: ['Recipient', 'Address', 'Shipping'],
    fields: [
      { key: 'name', kind: 'input', types: ['text'], make: 'name',
        labels: ['Full name', 'Name', 'Recipient', 'Name on order', 'Deliver to'],
        ids: ['name', 'ship-name', 'recipient', 'fullname'], hints: ['First and last name'] },
      { key: 'street', kind: 'input', types: ['text'], make: 'street',
        labels: ['Street address', 'Address', 'Address line 1', 'Street', 'Street and number'],
        ids: ['street', 'address', 'address1', 'addr-line1', 'street-address'], hints: ['House number and street'] },
      { key: 'city', kind: 'input', types: ['text'], make: 'city',
        labels: ['City', 'Town', 'Town / City', 'City or town', 'Locality'],
        ids: ['city', 'town', 'locality', 'addr-city'] },
      { key: 'zip', kind: 'input', types: ['text', 'tel'], make: 'zip',
        labels: ['ZIP code', 'Zip', 'Postal code', 'Postcode', 'ZIP / Postal code'],
        ids: ['zip', 'postcode', 'postal-code', 'zipcode', 'addr-zip'], hints: ['5 digits'] },
    ],
    optional: [
      { kind: 'input', types: ['text'], labels: ['Apartment, suite (optional)', 'Address line 2'], ids: ['address2', 'apt'] },
      { kind: 'input', types: ['tel', 'text'], labels: ['Phone', 'Phone for the courier'], ids: ['phone', 'tel'] },
      { kind: 'input', types: ['text'], labels: ['Company (optional)', 'Delivery notes'], ids: ['company', 'notes'] },
    ],
    titles: ['Shipping address', 'Delivery address', 'Checkout', 'Where should we send it?', 'Billing address'],
    submits: ['Continue', 'Place order', 'Save address', 'Next', 'Continue to payment', 'Ship here'],
    checks: ['Billing address is the same', 'Save this address', 'Gift wrap'],
    links: ['Back to cart', 'Shipping rates', 'Return policy'],
    utterance: function (v, rng) {
      const addr = q(v.street) + ', ' + q(v.city) + ' ' + q(v.zip);
      return rng.choice([
        'Ship the order to ' + q(v.name) + ' at ' + addr + '.',
        'Enter the address: name ' + q(v.name) + ', street ' + q(v.street) + ', city ' + q(v.city) + ', zip ' + q(v.zip) + '.',
      ]);
    },
  });
})();
