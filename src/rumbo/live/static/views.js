// The two 3-D views (three.js): raw samples with the fitted ellipsoid, and calibrated
// samples on the unit sphere whose coverage cells fill in. Body frame FRD (x nose, y right,
// z down) is drawn with down pointing down: scene = (y, -z, -x).
import * as THREE from './vendor/three.module.min.js';
import { OrbitControls } from './vendor/OrbitControls.js';

export const toScene = (x, y, z) => [y, -z, -x];
// The rotation body → scene as a 3×3 row-major matrix.
const M = [[0, 1, 0], [0, 0, -1], [-1, 0, 0]];

function label(text, colour) {
  const canvas = document.createElement('canvas');
  canvas.width = 256; canvas.height = 64;
  const g = canvas.getContext('2d');
  g.font = '32px system-ui, sans-serif'; g.fillStyle = colour; g.textAlign = 'center'; g.textBaseline = 'middle';
  g.fillText(text, 128, 32);
  const sprite = new THREE.Sprite(new THREE.SpriteMaterial({ map: new THREE.CanvasTexture(canvas), depthTest: false }));
  sprite.scale.set(0.5, 0.125, 1);
  return sprite;
}

// The body axes (nose, right, down) as arrows with labels, of length 1 around the origin.
function bodyAxes() {
  const group = new THREE.Group();
  const axes = [[[1, 0, 0], 'nose +x', '#ff7b72'], [[0, 1, 0], 'right +y', '#7ee787'], [[0, 0, 1], 'down +z', '#79c0ff']];
  for (const [axis, text, colour] of axes) {
    const d = new THREE.Vector3(...toScene(...axis));
    group.add(new THREE.ArrowHelper(d, new THREE.Vector3(), 1.25, colour, 0.08, 0.05));
    const tag = label(text, colour);
    tag.position.copy(d.clone().multiplyScalar(1.45));
    group.add(tag);
  }
  return group;
}

class PointCloud {
  constructor(size) {
    this.capacity = 0;
    this.count = 0;
    this.material = new THREE.PointsMaterial({ size, vertexColors: true, sizeAttenuation: false });
    this.points = new THREE.Points(new THREE.BufferGeometry(), this.material);
    this.points.frustumCulled = false;
    this.grow(1 << 14);
  }

  grow(capacity) {
    const position = new Float32Array(capacity * 3);
    const colour = new Float32Array(capacity * 3);
    if (this.capacity) {
      position.set(this.points.geometry.attributes.position.array.subarray(0, this.count * 3));
      colour.set(this.points.geometry.attributes.color.array.subarray(0, this.count * 3));
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(position, 3).setUsage(THREE.DynamicDrawUsage));
    geometry.setAttribute('color', new THREE.BufferAttribute(colour, 3).setUsage(THREE.DynamicDrawUsage));
    this.points.geometry.dispose();
    this.points.geometry = geometry;
    this.capacity = capacity;
    geometry.setDrawRange(0, this.count);
  }

  // Write n points from index start: set(i, positionArray, colourArray, offset) fills one.
  write(start, n, fill) {
    while (start + n > this.capacity) this.grow(this.capacity * 2);
    const { position, color } = this.points.geometry.attributes;
    for (let i = start; i < start + n; i++) fill(i, position.array, color.array, 3 * i);
    this.count = Math.max(this.count, start + n);
    position.needsUpdate = true; color.needsUpdate = true;
    this.points.geometry.setDrawRange(0, this.count);
  }

  clear() { this.count = 0; this.points.geometry.setDrawRange(0, 0); }
}

class View {
  constructor(container, distance) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: false });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.renderer.setClearColor(0x101317);
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.001, 1e7);
    this.camera.position.set(distance * 0.9, distance * 0.5, distance * 1.2);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = true;
    this.dirty = true; // drawn only when something changed: a still page costs nothing
    this.controls.addEventListener('change', () => { this.dirty = true; });
    this.resize();
    new ResizeObserver(() => this.resize()).observe(container);
  }

  resize() {
    const width = this.container.clientWidth || 300;
    const height = this.container.clientHeight || width;
    this.renderer.setSize(width, height, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.dirty = true;
  }

  // Draw if anything changed; returns whether it drew.
  render() {
    this.controls.update();
    if (!this.dirty) return false;
    this.dirty = false;
    this.renderer.render(this.scene, this.camera);
    return true;
  }
}

// Colour of a calibrated point by its distance from the unit sphere (green near, red far).
function radialColour(radius, out, k) {
  const error = Math.abs(radius - 1);
  const t = Math.min(1, error / 0.06);
  out[k] = 0.25 + 0.75 * t; out[k + 1] = 0.85 - 0.6 * t; out[k + 2] = 0.45 - 0.3 * t;
}

// The cells of the calibrated sphere: one mesh whose faces carry the colour of their cell.
function cellSphere(cells) {
  const geometry = new THREE.SphereGeometry(0.985, 48, 32);
  const position = geometry.attributes.position;
  const colour = new Float32Array(position.count * 3);
  geometry.setAttribute('color', new THREE.BufferAttribute(colour, 3));
  const index = geometry.index.array;
  // Each face's cell, from its centroid in body coordinates (scene → body: x = -Z, y = X, z = -Y).
  const faceCell = new Int32Array(index.length / 3);
  for (let f = 0; f < faceCell.length; f++) {
    let sx = 0, sy = 0, sz = 0;
    for (let j = 0; j < 3; j++) {
      const v = index[3 * f + j];
      sx += position.getX(v); sy += position.getY(v); sz += position.getZ(v);
    }
    faceCell[f] = cellIndex(cells, -sz, sx, -sy);
  }
  const flat = geometry.toNonIndexed();
  flat.setAttribute('color', new THREE.BufferAttribute(new Float32Array(flat.attributes.position.count * 3), 3));
  const mesh = new THREE.Mesh(flat, new THREE.MeshBasicMaterial({
    vertexColors: true, transparent: true, opacity: 0.35, side: THREE.DoubleSide, depthWrite: false,
  }));
  mesh.userData.faceCell = faceCell;
  return mesh;
}

// The cell index of a direction: rumbo.assess.coverage.SphereCells.index, in JavaScript.
export function cellIndex(cells, x, y, z) {
  const norm = Math.hypot(x, y, z) || 1;
  const c = Math.max(-1, Math.min(1, z / norm));
  const { boundaries, counts } = cells;
  let zone = 0;
  while (zone < counts.length - 1 && c < boundaries[zone + 1]) zone++;
  let first = 0;
  for (let i = 0; i < zone; i++) first += counts[i];
  let longitude = Math.atan2(y, x);
  if (longitude < 0) longitude += 2 * Math.PI;
  const sector = Math.min(Math.floor(longitude / (2 * Math.PI) * counts[zone]), counts[zone] - 1);
  return first + sector;
}

export class Views {
  constructor(rawContainer, calContainer) {
    this.raw = new View(rawContainer, 600);
    this.cal = new View(calContainer, 3.2);
    this.rawCloud = new PointCloud(2.5);
    this.calCloud = new PointCloud(2.5);
    this.raw.scene.add(this.rawCloud.points);
    this.cal.scene.add(this.calCloud.points);
    this.rawAxes = bodyAxes();
    this.raw.scene.add(this.rawAxes);
    this.cal.scene.add(bodyAxes());
    const wire = new THREE.LineSegments(
      new THREE.WireframeGeometry(new THREE.SphereGeometry(1, 24, 16)),
      new THREE.LineBasicMaterial({ color: 0x58a6ff, transparent: true, opacity: 0.35 }),
    );
    this.ellipsoid = wire;
    this.ellipsoid.matrixAutoUpdate = false;
    this.ellipsoid.visible = false;
    this.raw.scene.add(this.ellipsoid);
    this.cursor = [new THREE.Mesh(new THREE.SphereGeometry(1, 12, 8), new THREE.MeshBasicMaterial({ color: 0xffffff })),
      new THREE.Mesh(new THREE.SphereGeometry(0.03, 12, 8), new THREE.MeshBasicMaterial({ color: 0xffffff }))];
    this.raw.scene.add(this.cursor[0]); this.cal.scene.add(this.cursor[1]);
    this.cells = null;
    this.calibration = null;
    this.raws = new Float32Array(0);
    this.count = 0;
    this.centred = false;
    // Turning one view turns the other.
    const link = (from, to) => from.controls.addEventListener('change', () => {
      if (this.linking) return;
      this.linking = true;
      const direction = from.camera.position.clone().sub(from.controls.target).normalize();
      const distance = to.camera.position.distanceTo(to.controls.target);
      to.camera.position.copy(to.controls.target).addScaledVector(direction, distance);
      to.camera.up.copy(from.camera.up);
      to.camera.lookAt(to.controls.target);
      this.linking = false;
    });
    link(this.raw, this.cal); link(this.cal, this.raw);
  }

  setCells(cells) {
    this.cells = cells;
    if (this.cellMesh) this.cal.scene.remove(this.cellMesh);
    this.cellMesh = cellSphere(cells);
    this.cal.scene.add(this.cellMesh);
  }

  reset() {
    this.rawCloud.clear(); this.calCloud.clear();
    this.count = 0; this.calibration = null; this.ellipsoid.visible = false; this.centred = false;
    this.changed();
  }

  // Append raw samples (a flat array x, y, z, ...) at index start.
  addPoints(start, values) {
    const n = values.length / 3;
    if (this.raws.length < (start + n) * 3) {
      const grown = new Float32Array(Math.max((start + n) * 3, this.raws.length * 2, 3 << 14));
      grown.set(this.raws.subarray(0, this.count * 3));
      this.raws = grown;
    }
    this.raws.set(values, start * 3);
    this.count = Math.max(this.count, start + n);
    this.rawCloud.write(start, n, (i, p, c, k) => {
      const s = toScene(this.raws[3 * i], this.raws[3 * i + 1], this.raws[3 * i + 2]);
      p[k] = s[0]; p[k + 1] = s[1]; p[k + 2] = s[2];
      c[k] = 0.55; c[k + 1] = 0.7; c[k + 2] = 0.95;
    });
    this.writeCalibrated(start, n);
    if (!this.centred && this.count >= 20) this.centreOn(this.mean(), this.spread());
    const last = toScene(...this.raws.subarray(3 * (this.count - 1), 3 * this.count));
    this.cursor[0].position.set(...last);
    this.changed();
  }

  mean() {
    const m = [0, 0, 0];
    for (let i = 0; i < this.count; i++) for (let j = 0; j < 3; j++) m[j] += this.raws[3 * i + j] / this.count;
    return m;
  }

  spread() {
    const m = this.mean();
    let s = 0;
    for (let i = 0; i < this.count; i++) for (let j = 0; j < 3; j++) s += (this.raws[3 * i + j] - m[j]) ** 2;
    return Math.sqrt(s / Math.max(1, this.count)) || 1;
  }

  // Point the raw view at a body-frame centre with a radius in view.
  centreOn(centre, radius) {
    this.centred = true;
    const target = new THREE.Vector3(...toScene(...centre));
    const view = this.raw;
    const direction = view.camera.position.clone().sub(view.controls.target).normalize();
    view.controls.target.copy(target);
    view.camera.position.copy(target).addScaledVector(direction, radius * 4.2);
    view.camera.near = radius * 0.01; view.camera.far = radius * 100;
    view.camera.updateProjectionMatrix();
    this.rawAxes.position.copy(target);
    this.rawAxes.scale.setScalar(radius);
    this.cursor[0].scale.setScalar(radius * 0.03);
    this.rawCloud.material.size = 2.5;
  }

  calibrated(i) {
    const { offset, matrix, field_strength: s } = this.calibration;
    const d = [this.raws[3 * i] - offset[0], this.raws[3 * i + 1] - offset[1], this.raws[3 * i + 2] - offset[2]];
    return [0, 1, 2].map((r) => (matrix[3 * r] * d[0] + matrix[3 * r + 1] * d[1] + matrix[3 * r + 2] * d[2]) / s);
  }

  writeCalibrated(start, n) {
    if (!this.calibration) return;
    this.calCloud.write(start, n, (i, p, c, k) => {
      const v = this.calibrated(i);
      const s = toScene(...v);
      p[k] = s[0]; p[k + 1] = s[1]; p[k + 2] = s[2];
      radialColour(Math.hypot(...v), c, k);
    });
    const last = toScene(...this.calibrated(this.count - 1));
    this.cursor[1].position.set(...last);
  }

  // A new fit: the ellipsoid in the raw view, every calibrated point again, the cells' colours.
  setFit(fit) {
    if (!fit.calibration) return;
    this.calibration = fit.calibration;
    const { offset, ellipsoid: e } = fit.calibration;
    // scene = M (offset + E u_body), u_body = Mᵀ u_scene: the matrix M E Mᵀ and the shift M offset.
    const A = [0, 1, 2].map((r) => [0, 1, 2].map((c) => {
      let sum = 0;
      for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) sum += M[r][i] * e[3 * i + j] * M[c][j];
      return sum;
    }));
    const shift = toScene(...offset);
    this.ellipsoid.matrix.set(A[0][0], A[0][1], A[0][2], shift[0], A[1][0], A[1][1], A[1][2], shift[1],
      A[2][0], A[2][1], A[2][2], shift[2], 0, 0, 0, 1);
    this.ellipsoid.visible = true;
    const radius = Math.cbrt(Math.abs(new THREE.Matrix3().set(...e).determinant()));
    const target = new THREE.Vector3(...shift);
    if (target.distanceTo(this.raw.controls.target) > 0.15 * radius) this.centreOn(offset, radius);
    this.calCloud.clear();
    this.writeCalibrated(0, this.count);
    if (this.cellMesh && fit.coverage) this.colourCells(fit.coverage.counts);
    this.changed();
  }

  colourCells(counts) {
    const mesh = this.cellMesh;
    const colour = mesh.geometry.attributes.color;
    const faceCell = mesh.userData.faceCell;
    for (let f = 0; f < faceCell.length; f++) {
      const n = counts[faceCell[f]];
      const rgb = n > 0 ? [0.15, 0.55 + Math.min(0.35, n / 200), 0.3] : [0.55, 0.12, 0.12];
      for (let j = 0; j < 3; j++) colour.setXYZ(3 * f + j, ...rgb);
    }
    colour.needsUpdate = true;
  }

  changed() { this.raw.dirty = true; this.cal.dirty = true; }

  // Draw both views where needed; returns how many were drawn.
  render() { return Number(this.raw.render()) + Number(this.cal.render()); }

  // Turn both views continuously (the benchmark's way to make every frame draw).
  spin(on) { this.raw.controls.autoRotate = on; this.raw.controls.autoRotateSpeed = 4; }
}
