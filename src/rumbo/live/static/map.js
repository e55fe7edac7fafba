// The coverage map: the equal-area cells of the sphere of field directions (body frame),
// unrolled as a Lambert cylindrical equal-area map — longitude across (0° = the nose),
// z down the page from +1 (the field out of the underside) to −1 (out of the top) —
// where every cell is a rectangle of the same area.
export class CoverageMap {
  constructor(canvas) {
    this.canvas = canvas;
    this.g = canvas.getContext('2d');
    this.cells = null;
    this.counts = null;
    this.dot = null;
  }

  setCells(cells) { this.cells = cells; this.draw(); }
  setCounts(counts) { this.counts = counts; this.draw(); }
  setDirection(direction) { this.dot = direction; this.draw(); }

  draw() {
    const { g, canvas, cells } = this;
    const W = canvas.width, H = canvas.height, top = 14, bottom = H - 16, left = 4, right = W - 4;
    g.fillStyle = '#101317'; g.fillRect(0, 0, W, H);
    if (!cells) return;
    const y = (z) => top + (1 - z) / 2 * (bottom - top);
    const x = (longitude) => left + longitude / (2 * Math.PI) * (right - left);
    let k = 0;
    for (let zone = 0; zone < cells.counts.length; zone++) {
      const y0 = y(cells.boundaries[zone]), y1 = y(cells.boundaries[zone + 1]);
      const n = cells.counts[zone];
      for (let s = 0; s < n; s++, k++) {
        const count = this.counts ? this.counts[k] : 0;
        g.fillStyle = count > 0 ? `rgb(40, ${Math.round(130 + Math.min(110, count))}, 70)` : '#5a1d1d';
        const x0 = x(2 * Math.PI * s / n), x1 = x(2 * Math.PI * (s + 1) / n);
        g.fillRect(x0 + 0.5, y0 + 0.5, x1 - x0 - 1, y1 - y0 - 1);
      }
    }
    g.fillStyle = '#9aa4b2'; g.font = '11px system-ui, sans-serif'; g.textBaseline = 'alphabetic';
    const names = [['nose', 'left'], ['right', 'center'], ['tail', 'center'], ['left', 'center'], ['nose', 'right']];
    names.forEach(([name, align], i) => { g.textAlign = align; g.fillText(name, x(i * Math.PI / 2), H - 3); });
    g.textAlign = 'left'; g.fillText('underside (+z) at the top, top (−z) at the bottom', left, 11);
    g.textAlign = 'right'; g.fillText('cells: ' + cells.counts.reduce((a, b) => a + b, 0), right, 11);
    if (this.dot) {
      const [dx, dy, dz] = this.dot;
      const norm = Math.hypot(dx, dy, dz) || 1;
      let longitude = Math.atan2(dy, dx); if (longitude < 0) longitude += 2 * Math.PI;
      g.beginPath(); g.arc(x(longitude), y(dz / norm), 4, 0, 2 * Math.PI);
      g.fillStyle = '#ffffff'; g.fill();
    }
  }
}
