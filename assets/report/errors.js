// Every error the page meets (script errors, rejected promises, console.error) is counted on
// <html data-errors> and listed in #page-errors, so that a reader (and the browser test) sees it.
(() => {
  const errors = [];
  const note = (message) => {
    errors.push(String(message));
    document.documentElement.dataset.errors = String(errors.length);
    const list = document.getElementById('page-errors');
    if (list) list.textContent = errors.join('\n');
  };
  document.documentElement.dataset.errors = '0';
  addEventListener('error', (e) => note(e.message || e.type));
  addEventListener('unhandledrejection', (e) => note(e.reason && e.reason.stack ? e.reason.stack : e.reason));
  const consoleError = console.error.bind(console);
  console.error = (...args) => { note(args.join(' ')); consoleError(...args); };
  addEventListener('DOMContentLoaded', () => {
    const list = document.createElement('pre');
    list.id = 'page-errors';
    list.textContent = errors.join('\n');
    document.body.prepend(list);
  });
})();
