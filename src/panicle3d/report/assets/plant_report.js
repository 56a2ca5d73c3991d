// The plant report's viewer: the clouds packed by report/cloud_payload.h, drawn with
// three.js, with a toggle per cloud, point size, and panicle highlighting from the table.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('p3d-data').textContent);
  const viewer = document.getElementById('viewer');

  function decodeBase64(text) {
    const binary = atob(text);
    const bytes = new Uint8Array(binary.length);
    for (let i = 0; i < binary.length; ++i) bytes[i] = binary.charCodeAt(i);
    return bytes.buffer;
  }

  // A distinct colour per panicle id (golden-angle hues), so neighbours differ.
  function panicleColour(id) {
    const c = new THREE.Color();
    c.setHSL((id * 0.618033988749895) % 1, 0.85, 0.55);
    return [Math.round(c.r * 255), Math.round(c.g * 255), Math.round(c.b * 255)];
  }

  function paintPanicles(cloud, selected) {
    const colour = cloud.geometry.getAttribute('color');
    const ids = cloud.userData.panicle;
    for (let i = 0; i < ids.length; ++i) {
      let rgb = panicleColour(ids[i]);
      if (selected > 0 && ids[i] !== selected) rgb = [70, 70, 70];
      if (selected > 0 && ids[i] === selected) rgb = [255, 235, 40];
      colour.array.set(rgb, 3 * i);
    }
    colour.needsUpdate = true;
  }

  function buildCloud(spec, buffer) {
    const n = spec.shown;
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(new Uint16Array(buffer, 0, 3 * n), 3));
    let offset = 6 * n;
    const material = new THREE.PointsMaterial({ size: 2, sizeAttenuation: false });
    const points = new THREE.Points(geometry, material);
    if (spec.has_panicle) {
      points.userData.panicle = new Uint16Array(buffer, offset, n);
      offset += 2 * n;
    }
    points.userData.paint = spec.has_panicle && !spec.has_colour && spec.colour_by_panicle;
    if (spec.has_colour) {
      geometry.setAttribute('color', new THREE.BufferAttribute(new Uint8Array(buffer, offset, 3 * n), 3, true));
      material.vertexColors = THREE.VertexColors;
    } else if (points.userData.paint) {
      geometry.setAttribute('color', new THREE.BufferAttribute(new Uint8Array(3 * n), 3, true));
      material.vertexColors = THREE.VertexColors;
      paintPanicles(points, 0);
    } else {
      material.color = new THREE.Color(spec.colour);
    }
    // Later clouds (PM over SSRM) win where they share a voxel centre.
    material.depthFunc = THREE.LessEqualDepth;
    points.renderOrder = spec.order;
    points.scale.setScalar(data.step_mm);
    points.position.fromArray(data.origin_mm);
    points.visible = spec.visible;
    points.name = spec.name;
    return points;
  }

  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(0x15181c);
  viewer.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(40, 1, 1, 100000);
  camera.up.set(0, 0, 1);
  const controls = new THREE.OrbitControls(camera, renderer.domElement);
  performance.mark('p3d-start');
  const clouds = data.clouds.map(function (spec) {
    const points = buildCloud(spec, decodeBase64(document.getElementById('cloud-' + spec.name).textContent));
    scene.add(points);
    return points;
  });

  function render() {
    renderer.render(scene, camera);
    viewer.dataset.pointsDrawn = String(renderer.info.render.points);
  }

  // From the side and a little above, at the distance where the plant's height (or its
  // width, in a narrow viewer) fills the view.
  function frame() {
    const lo = new THREE.Vector3().fromArray(data.bbox_min_mm), hi = new THREE.Vector3().fromArray(data.bbox_max_mm);
    const centre = lo.clone().add(hi).multiplyScalar(0.5);
    const size = hi.clone().sub(lo);
    const tan = Math.tan(camera.fov * Math.PI / 360);
    const aspect = Math.max(0.1, viewer.clientWidth / Math.max(1, viewer.clientHeight));
    const distance = 1.1 * Math.max(1, size.z / 2 / tan, Math.max(size.x, size.y) / 2 / (tan * aspect)) +
                     Math.max(size.x, size.y) / 2;
    const direction = new THREE.Vector3(0.45, -1, 0.25).normalize();
    controls.target.copy(centre);
    camera.position.copy(centre).addScaledVector(direction, distance);
    camera.near = distance / 100;
    camera.far = distance * 20;
    camera.updateProjectionMatrix();
    controls.update();
  }

  function resize() {
    const w = viewer.clientWidth, h = viewer.clientHeight;
    renderer.setSize(w, h, false);
    renderer.domElement.style.width = w + 'px';
    renderer.domElement.style.height = h + 'px';
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
  }

  document.querySelectorAll('input[data-cloud]').forEach(function (box) {
    box.addEventListener('change', function () {
      clouds.forEach(function (c) { if (c.name === box.dataset.cloud) c.visible = box.checked; });
      render();
    });
  });
  const size = document.getElementById('point-size');
  size.addEventListener('input', function () {
    clouds.forEach(function (c) { c.material.size = Number(size.value); });
    render();
  });
  document.getElementById('reset-view').addEventListener('click', function () { frame(); render(); });

  let selected = 0;
  document.querySelectorAll('tr[data-panicle]').forEach(function (row) {
    row.addEventListener('click', function () {
      const id = Number(row.dataset.panicle);
      selected = selected === id ? 0 : id;
      document.querySelectorAll('tr[data-panicle]').forEach(function (r) {
        r.classList.toggle('selected', Number(r.dataset.panicle) === selected);
      });
      clouds.forEach(function (c) { if (c.userData.paint) paintPanicles(c, selected); });
      viewer.dataset.selectedPanicle = String(selected);
      render();
    });
  });

  performance.mark('p3d-decoded');
  window.addEventListener('resize', function () { resize(); render(); });
  resize();
  frame();
  render();
  controls.addEventListener('change', render);
  renderer.getContext().finish();  // the first frame drawn, not just submitted
  performance.mark('p3d-drawn');
  document.body.dataset.ready = '1';
})();
