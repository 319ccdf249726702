// The object table: a click on a header sorts by it (numbers by their data-sort value, again to
// reverse); the filter keeps the rows whose text contains every word typed.
(() => {
  const table = document.getElementById('object-table');
  if (!table) return;
  const body = table.tBodies[0];
  const rows = Array.from(body.rows);
  const count = document.getElementById('object-count');
  const showCount = (shown) => { count.textContent = `${shown} of ${rows.length} rows`; };
  showCount(rows.length);
  const key = (row, column, numeric) => {
    const cell = row.cells[column];
    if (!cell) return numeric ? -Infinity : '';
    return numeric ? Number(cell.dataset.sort ?? cell.textContent) : cell.textContent.toLowerCase();
  };
  Array.from(table.tHead.rows[0].cells).forEach((header, column) => {
    header.tabIndex = 0;
    const sort = () => {
      const numeric = header.dataset.numeric === 'true';
      const ascending = header.getAttribute('aria-sort') !== 'ascending';
      for (const h of table.tHead.rows[0].cells) h.removeAttribute('aria-sort');
      header.setAttribute('aria-sort', ascending ? 'ascending' : 'descending');
      const sorted = rows.slice().sort((a, b) => {
        const [x, y] = [key(a, column, numeric), key(b, column, numeric)];
        return (x < y ? -1 : x > y ? 1 : 0) * (ascending ? 1 : -1);
      });
      body.append(...sorted);
    };
    header.addEventListener('click', sort);
    header.addEventListener('keydown', (e) => { if (e.key === 'Enter') sort(); });
  });
  document.getElementById('object-filter').addEventListener('input', (e) => {
    const words = e.target.value.toLowerCase().split(/\s+/).filter(Boolean);
    let shown = 0;
    for (const row of rows) {
      const text = row.textContent.toLowerCase();
      const keep = words.every((w) => text.includes(w));
      row.hidden = !keep;
      shown += keep;
    }
    showCount(shown);
  });
})();
