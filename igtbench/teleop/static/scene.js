// The 3-D view of igtbench, shared by the live page (igtbench teleop) and the replays of
// igtbench view: three.js with a depth buffer, z up. No network: three.js is passed in by the page
// (vendored in the package), the scene comes from the server or from the replay file.
//
// createView(THREE, canvas, scene) -> view
//   scene: {hulls: [{link, name?, vertices, faces, colour}], obstacles: [{name, vertices, faces, colour?}], ee_link}
//   view.update({poses, points, n_current, pair, target})  poses: per link a 3x4 row-major pose
//   view.render(), view.frame() (camera to the whole scene), view.setCamera({az, el, dist, target})
//   view.project([x, y, z]) -> [px, py] in CSS pixels, view.pixel(px, py) -> [r, g, b, a]
//   view.setVisible("robot" | "obstacles" | "overlay", bool)

export const COLOURS = { table: 0x9a9a9a, patient: 0xd6b296, current: 0x111111, future: 0xff8c00, pair: 0xd62728,
                         ghost: 0x2ea03c };

export function obstacleColour(o) {
  // The server gives each obstacle its colour (by index); older replays named them only.
  if (o.colour) return o.colour;
  return o.name.startsWith("table") || o.name === "pedestal" ? COLOURS.table : COLOURS.patient;
}

export function createView(THREE, canvas, scene) {
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setClearColor(0xf2f4f7, 1);
  const world = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(40, 1, 0.05, 50);
  camera.up.set(0, 0, 1);
  world.add(new THREE.HemisphereLight(0xffffff, 0x8a8f99, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.4);
  sun.position.set(1.5, -2.0, 4.0);
  world.add(sun);

  const geometry = (vertices, faces) => {
    const g = new THREE.BufferGeometry();
    // Flat shading needs each triangle's own vertices: no shared normals.
    const pos = new Float32Array(faces.length * 9);
    faces.forEach((f, i) => f.forEach((v, j) => pos.set(vertices[v], 9 * i + 3 * j)));
    g.setAttribute("position", new THREE.BufferAttribute(pos, 3));
    g.computeVertexNormals();
    g.computeBoundingBox();
    return g;
  };

  const groups = { robot: new THREE.Group(), obstacles: new THREE.Group(), overlay: new THREE.Group() };
  for (const g of Object.values(groups)) world.add(g);

  for (const o of scene.obstacles) {
    const mesh = new THREE.Mesh(geometry(o.vertices, o.faces),
      new THREE.MeshLambertMaterial({ color: obstacleColour(o), flatShading: true }));
    mesh.name = o.name;
    groups.obstacles.add(mesh);
  }
  const links = [];  // one group per link, moved by its pose
  const hullMeshes = scene.hulls.map((h) => {
    while (links.length <= h.link) {
      const g = new THREE.Group();
      g.matrixAutoUpdate = false;
      links.push(g);
      groups.robot.add(g);
    }
    const mesh = new THREE.Mesh(geometry(h.vertices, h.faces),
      new THREE.MeshLambertMaterial({ color: new THREE.Color(h.colour), flatShading: true }));
    mesh.name = h.name || `hull ${h.link}`;
    links[h.link].add(mesh);
    return mesh;
  });

  // The target ghost: the detector's hulls at the target pose, see-through but with solid edges.
  const ghost = new THREE.Group();
  groups.overlay.add(ghost);
  const ghostMaterial = new THREE.MeshBasicMaterial({ color: COLOURS.ghost, transparent: true, opacity: 0.35,
                                                      depthWrite: false, side: THREE.DoubleSide });
  const ghostEdges = new THREE.LineBasicMaterial({ color: 0x1b6e2a });
  const detectorHulls = scene.hulls.filter((h) => h.link === scene.ee_link);

  // Tracked points and the true closest pair, drawn on top of everything (no depth test).
  const onTop = (m) => { m.depthTest = false; m.depthWrite = false; m.transparent = true; return m; };
  const dot = new THREE.SphereGeometry(1, 12, 8);
  const maxPoints = 64;
  const pointMeshes = [COLOURS.current, COLOURS.future].map((c) => {
    const m = new THREE.InstancedMesh(dot, onTop(new THREE.MeshBasicMaterial({ color: c })), maxPoints);
    m.renderOrder = 10;
    m.count = 0;
    groups.overlay.add(m);
    return m;
  });
  const pairMaterial = onTop(new THREE.MeshBasicMaterial({ color: COLOURS.pair }));
  const pairRod = new THREE.Mesh(new THREE.CylinderGeometry(1, 1, 1, 12), pairMaterial);
  const pairEnds = [0, 1].map(() => new THREE.Mesh(dot, pairMaterial));
  for (const m of [pairRod, ...pairEnds]) { m.renderOrder = 11; m.frustumCulled = false; groups.overlay.add(m); }

  const cam = { az: -2.2, el: 0.45, dist: 4.0, target: [0, 0, 0] };
  let last = null;

  function setCamera(c) { Object.assign(cam, c); placeCamera(); }

  function placeCamera() {
    const ce = Math.cos(cam.el);
    camera.position.set(cam.target[0] + cam.dist * ce * Math.cos(cam.az), cam.target[1] + cam.dist * ce * Math.sin(cam.az),
                        cam.target[2] + cam.dist * Math.sin(cam.el));
    camera.lookAt(cam.target[0], cam.target[1], cam.target[2]);
    camera.updateMatrixWorld();
  }

  function frame() {
    // The camera sees the whole scene (robot and obstacles) with a small margin.
    const box = new THREE.Box3();
    world.updateMatrixWorld(true);
    for (const g of [groups.robot, groups.obstacles]) if (g.visible) box.expandByObject(g);
    if (box.isEmpty()) return;
    const sphere = box.getBoundingSphere(new THREE.Sphere());
    const fov = THREE.MathUtils.degToRad(camera.fov), aspect = Math.max(camera.aspect, 1e-3);
    const half = Math.min(fov / 2, Math.atan(Math.tan(fov / 2) * aspect));
    cam.target = sphere.center.toArray();
    cam.dist = 1.08 * sphere.radius / Math.sin(half);
    // Then closer, until the box's corners span 90 % of the view's narrower side.
    const corners = [];
    for (const x of [box.min.x, box.max.x]) for (const y of [box.min.y, box.max.y]) for (const z of [box.min.z, box.max.z])
      corners.push(new THREE.Vector3(x, y, z));
    for (let i = 0; i < 4; i++) {
      placeCamera();
      camera.updateProjectionMatrix();
      let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
      for (const c of corners) {
        const v = c.clone().project(camera);
        lo = [Math.min(lo[0], v.x), Math.min(lo[1], v.y)];
        hi = [Math.max(hi[0], v.x), Math.max(hi[1], v.y)];
      }
      const extent = Math.max(hi[0] - lo[0], hi[1] - lo[1]) / 2;  // of the NDC half-size 1
      // Recentre on the projected box, then scale the distance (apparent size ~ 1 / distance).
      const centre = new THREE.Vector3((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, 0.5).unproject(camera);
      const dir = centre.sub(camera.position).normalize();
      const t = new THREE.Vector3(...cam.target).sub(camera.position).dot(dir);
      cam.target = camera.position.clone().add(dir.multiplyScalar(t)).toArray();
      cam.dist *= extent / 0.9;
    }
    placeCamera();
  }

  function resize() {
    const w = Math.max(1, canvas.clientWidth), h = Math.max(1, canvas.clientHeight);
    const dpr = window.devicePixelRatio || 1;
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      renderer.setPixelRatio(dpr);
      renderer.setSize(w, h, false);
    }
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }

  function update(state) {
    last = state;
    state.poses.forEach((p, i) => {
      if (!links[i]) return;
      links[i].matrix.set(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10], p[11], 0, 0, 0, 1);
      links[i].matrixWorldNeedsUpdate = true;
    });
    ghost.clear();
    if (state.target) {
      state.target.forEach((verts, i) => {
        const g = geometry(verts, detectorHulls[i].faces);
        ghost.add(new THREE.Mesh(g, ghostMaterial));
        ghost.add(new THREE.LineSegments(new THREE.EdgesGeometry(g, 20), ghostEdges));
      });
    }
    // Sizes in world units, scaled with the camera's distance so that they stay a few pixels.
    const px = cam.dist * Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2) / Math.max(200, canvas.clientHeight / 2);
    const m = new THREE.Matrix4();
    const n = state.points.length, nc = Math.min(state.n_current, n);
    [[0, nc], [nc, n]].forEach(([a, b], which) => {
      const mesh = pointMeshes[which];
      mesh.count = Math.min(maxPoints, Math.max(0, b - a));
      for (let i = 0; i < mesh.count; i++) {
        const p = state.points[a + i], r = (which ? 4.5 : 3.5) * px;
        mesh.setMatrixAt(i, m.makeScale(r, r, r).setPosition(p[0], p[1], p[2]));
      }
      mesh.instanceMatrix.needsUpdate = true;
    });
    const [a, b] = state.pair.map((p) => new THREE.Vector3(p[0], p[1], p[2]));
    const len = a.distanceTo(b), mid = a.clone().add(b).multiplyScalar(0.5);
    pairRod.position.copy(mid);
    pairRod.scale.set(2.5 * px, Math.max(len, 1e-6), 2.5 * px);
    pairRod.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0),
      len > 1e-9 ? b.clone().sub(a).normalize() : new THREE.Vector3(0, 1, 0));
    pairEnds[0].position.copy(a);
    pairEnds[1].position.copy(b);
    // Larger than the tracked points (4.5 px) and drawn after them: a pair a few mm apart stays
    // a visible red mark, never a 1-2 px dot under the future points.
    for (const e of pairEnds) e.scale.setScalar(6 * px);
  }

  function render() {
    resize();
    placeCamera();
    if (last) update(last);  // the overlay's sizes follow the zoom
    renderer.render(world, camera);
  }

  function project(p) {
    const v = new THREE.Vector3(p[0], p[1], p[2]).project(camera);
    return [(v.x + 1) / 2 * canvas.clientWidth, (1 - v.y) / 2 * canvas.clientHeight];
  }

  function pixel(x, y) {
    const gl = renderer.getContext(), dpr = renderer.getPixelRatio();
    const out = new Uint8Array(4);
    gl.readPixels(Math.round(x * dpr), Math.round(gl.drawingBufferHeight - 1 - y * dpr), 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, out);
    return Array.from(out);
  }

  function setVisible(group, visible) { groups[group].visible = visible; }

  // Drag to rotate, wheel to zoom.
  let drag = null;
  canvas.addEventListener("mousedown", (e) => { drag = [e.clientX, e.clientY]; });
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    cam.az -= (e.clientX - drag[0]) * 0.008;
    cam.el = Math.max(-1.4, Math.min(1.5, cam.el + (e.clientY - drag[1]) * 0.008));
    drag = [e.clientX, e.clientY];
    render();
  });
  canvas.addEventListener("wheel", (e) => {
    cam.dist = Math.max(0.5, Math.min(20, cam.dist * (e.deltaY > 0 ? 1.1 : 0.9)));
    e.preventDefault();
    render();
  }, { passive: false });
  window.addEventListener("resize", render);

  resize();
  return { update, render, frame, setCamera, project, pixel, setVisible, camera: cam, hulls: hullMeshes, renderer };
}
