// The batch report's glue: a sortable, filterable plant table and a scatter of two traits
// chosen from two lists. The histograms are SVG written by report/svg_charts.h.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('p3d-data').textContent);
  const table = document.getElementById('plants');
  const body = table.tBodies[0];
  const rows = Array.prototype.slice.call(body.rows);

  // Empty cells sort last whichever the direction, numbers as numbers, the rest as text.
  function compare(a, b, numeric) {
    if (a === '' || b === '') return a === b ? 0 : (a === '' ? 1 : -1);
    return numeric ? Number(a) - Number(b) : a.localeCompare(b);
  }

  function sortBy(th) {
    const column = th.cellIndex;
    const numeric = th.dataset.type === 'number';
    const ascending = th.dataset.sorted !== 'ascending';
    table.querySelectorAll('th').forEach(function (h) { delete h.dataset.sorted; });
    th.dataset.sorted = ascending ? 'ascending' : 'descending';
    const keyed = rows.map(function (row, i) { return { row: row, key: row.cells[column].dataset.value, i: i }; });
    keyed.sort(function (x, y) {
      const empty = x.key === '' || y.key === '';
      const c = compare(x.key, y.key, numeric);
      return (c === 0 ? x.i - y.i : (ascending || empty ? c : -c));
    });
    keyed.forEach(function (k) { body.appendChild(k.row); });
  }

  table.querySelectorAll('th').forEach(function (th) {
    th.addEventListener('click', function () { sortBy(th); });
  });

  const filter = document.getElementById('filter');
  const status = document.getElementById('status-filter');
  function applyFilter() {
    const text = filter.value.trim().toLowerCase();
    let shown = 0;
    rows.forEach(function (row) {
      const match = (!text || row.textContent.toLowerCase().indexOf(text) >= 0) &&
                    (!status.value || row.dataset.status === status.value);
      row.hidden = !match;
      if (match) ++shown;
    });
    table.dataset.shownRows = String(shown);
  }
  filter.addEventListener('input', applyFilter);
  status.addEventListener('change', applyFilter);

  const svgNs = 'http://www.w3.org/2000/svg';
  function element(name, attributes, text) {
    const e = document.createElementNS(svgNs, name);
    Object.keys(attributes).forEach(function (k) { e.setAttribute(k, attributes[k]); });
    if (text !== undefined) e.textContent = text;
    return e;
  }

  const xSelect = document.getElementById('scatter-x'), ySelect = document.getElementById('scatter-y');
  const plot = document.getElementById('scatter');
  function drawScatter() {
    while (plot.firstChild) plot.removeChild(plot.firstChild);
    const w = 560, h = 380, left = 70, right = 20, top = 20, bottom = 50;
    const points = data.plants.filter(function (p) {
      return typeof p[xSelect.value] === 'number' && typeof p[ySelect.value] === 'number';
    });
    plot.dataset.points = String(points.length);
    if (points.length === 0) {
      plot.appendChild(element('text', { x: w / 2, y: h / 2, 'text-anchor': 'middle' },
                               'no plant has both ' + xSelect.value + ' and ' + ySelect.value));
      return;
    }
    function range(key) {
      let lo = Infinity, hi = -Infinity;
      points.forEach(function (p) { lo = Math.min(lo, p[key]); hi = Math.max(hi, p[key]); });
      if (!(hi > lo)) { lo -= 1; hi += 1; }
      return [lo, hi];
    }
    const xr = range(xSelect.value), yr = range(ySelect.value);
    const sx = function (v) { return left + (v - xr[0]) / (xr[1] - xr[0]) * (w - left - right); };
    const sy = function (v) { return h - bottom - (v - yr[0]) / (yr[1] - yr[0]) * (h - top - bottom); };
    plot.appendChild(element('rect', { x: left, y: top, width: w - left - right, height: h - top - bottom, class: 'frame' }));
    [0, 0.5, 1].forEach(function (f) {
      const xv = xr[0] + f * (xr[1] - xr[0]), yv = yr[0] + f * (yr[1] - yr[0]);
      plot.appendChild(element('text', { x: sx(xv), y: h - bottom + 18, 'text-anchor': 'middle' }, xv.toPrecision(4)));
      plot.appendChild(element('text', { x: left - 6, y: sy(yv) + 4, 'text-anchor': 'end' }, yv.toPrecision(4)));
    });
    plot.appendChild(element('text', { x: (left + w - right) / 2, y: h - 8, 'text-anchor': 'middle', class: 'axis' }, xSelect.value));
    plot.appendChild(element('text', { x: 14, y: (top + h - bottom) / 2, 'text-anchor': 'middle', class: 'axis',
                                       transform: 'rotate(-90 14 ' + (top + h - bottom) / 2 + ')' }, ySelect.value));
    points.forEach(function (p) {
      const dot = element('circle', { cx: sx(p[xSelect.value]), cy: sy(p[ySelect.value]), r: 4, class: 'dot' });
      dot.appendChild(element('title', {}, p.plant + ': ' + p[xSelect.value] + ', ' + p[ySelect.value]));
      plot.appendChild(dot);
    });
  }
  xSelect.addEventListener('change', drawScatter);
  ySelect.addEventListener('change', drawScatter);
  applyFilter();
  drawScatter();
  document.body.dataset.ready = '1';
})();
