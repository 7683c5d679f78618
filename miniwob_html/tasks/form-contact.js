// form-contact: a procedurally varied contact form (form family "contact", see form-common.js).
// Instruction: name, email, message (a textarea). Success iff the main form's submit is
// clicked while the three boxes hold their values.
(function () {
  const q = function (s) { return '"' + s + '"'; };
  QWEB_FORMS.defineFamily({
    formId: 'contact', submitId: 'send', legends: ['Your details', 'Message', 'Contact'],
    fields: [
      { key: 'name', kind: 'input', types: ['text'], make: 'name',
        labels: ['Name', 'Your name', 'Full name', 'Contact name', 'Who are you?'],
        ids: ['name', 'contact-name', 'your-name', 'sender'], hints: ['First and last name'] },
      { key: 'email', kind: 'input', types: ['email', 'text'], make: 'email',
        labels: ['Email', 'E-mail', 'Your email', 'Email address', 'Reply to'],
        ids: ['email', 'contact-email', 'reply-to', 'mail'], hints: ['So we can reply', 'you@example.com'] },
      { key: 'message', kind: 'textarea', make: 'message',
        labels: ['Message', 'Your message', 'How can we help?', 'Comments', 'Enquiry', 'Details'],
        ids: ['message', 'msg', 'comments', 'body', 'enquiry'], hints: ['Type your message here', 'Tell us more'] },
    ],
    optional: [
      { kind: 'input', types: ['text'], labels: ['Subject', 'Topic'], ids: ['subject', 'topic'] },
      { kind: 'input', types: ['tel', 'text'], labels: ['Phone (optional)', 'Telephone'], ids: ['phone', 'tel'] },
      { kind: 'input', types: ['text'], labels: ['Company', 'Organisation'], ids: ['company', 'org'] },
    ],
    titles: ['Contact us', 'Get in touch', 'Send us a message', 'Write to us', 'Customer support'],
    submits: ['Send', 'Send message', 'Submit', 'Contact us', 'Send enquiry'],
    checks: ['Send me a copy', 'Subscribe to the newsletter', 'Call me back'],
    links: ['Visit our help centre', 'Opening hours', 'Find a store'],
    utterance: function (v, rng) {
      return rng.choice([
        'Send the message ' + q(v.message) + ' as ' + q(v.name) + ' with email ' + q(v.email) + '.',
        'Contact the site: name ' + q(v.name) + ', email ' + q(v.email) + ', message ' + q(v.message) + '.',
      ]);
    },
  });
})();
