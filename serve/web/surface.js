// The sculpted surface (SPEC §7: the depth where the stopping condition held, coloured by a
// metric) in 3D with Debian's three.js (r111, served under /three/). three.js is optional: when
// /api/health says it is missing, or the import or WebGL fails, a note says why and the rest
// of the page keeps working.

const THREE_URL = '/three/build/three.module.js'; // the jsm files import ../../../build/three.module.js
const LOADER_URL = '/three/examples/jsm/loaders/GLTFLoader.js';
const CONTROLS_URL = '/three/examples/jsm/controls/OrbitControls.js';

export class Surface {
    constructor(el) {
        this.el = el; // {view, note, which}
        this.available = null; // null: unknown yet, false: note shown
        this.lib = null;
        this.rid = null;
        el.which.addEventListener('change', () => this.rid && this.load(this.rid));
        if (el.metric) el.metric.addEventListener('change', () => this.rid && this.load(this.rid));
    }

    setHealth(health) {
        if (health && health.three === false) {
            this.available = false;
            this.note(`3D view off: the server has no three.js (${health.three_reason || 'libjs-three not installed'}). ` +
                'The .wrl and .glb downloads still work in any viewer.');
        }
    }

    note(text) {
        this.el.note.textContent = text;
        this.el.note.hidden = !text;
    }

    async library() {
        if (this.lib) return this.lib;
        try {
            const [THREE, { GLTFLoader }, { OrbitControls }] = await Promise.all([
                import(THREE_URL), import(LOADER_URL), import(CONTROLS_URL)]);
            this.lib = { THREE, GLTFLoader, OrbitControls };
            return this.lib;
        } catch (e) {
            this.available = false;
            this.note(`3D view off: three.js could not be loaded from /three/ (${e.message}).`);
            return null;
        }
    }

    ensureRenderer(THREE, OrbitControls) {
        if (this.renderer) return true;
        try {
            const canvas = document.createElement('canvas');
            const gl = canvas.getContext('webgl2') || canvas.getContext('webgl');
            if (!gl) throw new Error('this browser gives no WebGL context');
            this.renderer = new THREE.WebGLRenderer({ canvas, context: gl, antialias: true, preserveDrawingBuffer: true });
        } catch (e) {
            this.available = false;
            this.note(`3D view off: ${e.message}. Download sculpted.*.glb / .wrl below instead.`);
            return false;
        }
        const w = this.el.view.clientWidth || 480, h = this.el.view.clientHeight || 360;
        this.renderer.setPixelRatio(window.devicePixelRatio || 1);
        this.renderer.setSize(w, h);
        this.renderer.setClearColor(0xf4f4f4);
        this.el.view.replaceChildren(this.renderer.domElement);
        this.scene = new THREE.Scene();
        this.scene.add(new THREE.HemisphereLight(0xffffff, 0x444444, 1.0));
        const sun = new THREE.DirectionalLight(0xffffff, 0.6);
        sun.position.set(1, 2, 3);
        this.scene.add(sun);
        this.camera = new THREE.PerspectiveCamera(35, w / h, 0.01, 1e6);
        this.controls = new OrbitControls(this.camera, this.renderer.domElement);
        this.controls.addEventListener('change', () => this.render());
        return true;
    }

    render() {
        if (this.renderer) this.renderer.render(this.scene, this.camera);
    }

    /// Loads sculpted.a.glb or sculpted.b.glb of a result.
    async load(rid) {
        this.rid = rid;
        if (this.available === false) return;
        const lib = await this.library();
        if (!lib) return;
        const { THREE, GLTFLoader, OrbitControls } = lib;
        if (!this.ensureRenderer(THREE, OrbitControls)) return;
        const metric = this.el.metric && this.el.metric.value ? this.el.metric.value : 'ncells';
        const name = `sculpted.${this.el.which.value}.glb coloured by ${metric}`;
        const url = `/api/results/${encodeURIComponent(rid)}/surface/${this.el.which.value}.glb` +
            `?metric=${encodeURIComponent(metric)}`;
        this.note(`loading ${name}…`);
        let gltf;
        try {
            gltf = await new Promise((resolve, reject) => new GLTFLoader().load(url, resolve, undefined,
                (err) => reject(new Error(err && err.target && err.target.status ? `HTTP ${err.target.status}` : String(err && err.message || err)))));
        } catch (e) {
            this.note(`no sculpted surface for this result (${name}: ${e.message}); it needs the pdepth metric.`);
            return;
        }
        if (rid !== this.rid) return;
        if (this.model) this.scene.remove(this.model);
        this.model = gltf.scene;
        this.scene.add(this.model);
        // Fit the camera to the mesh.
        const box = new THREE.Box3().setFromObject(this.model);
        const centre = box.getCenter(new THREE.Vector3());
        const size = box.getSize(new THREE.Vector3()).length() || 1;
        this.camera.position.copy(centre).add(new THREE.Vector3(0.4, 0.5, 1).normalize().multiplyScalar(size * 1.6));
        this.camera.near = size / 1000;
        this.camera.far = size * 100;
        this.camera.updateProjectionMatrix();
        this.controls.target.copy(centre);
        this.controls.update();
        this.render();
        this.note(`${name}: drag to orbit, scroll to zoom.`);
        this.el.view.dataset.loaded = name;
    }
}
