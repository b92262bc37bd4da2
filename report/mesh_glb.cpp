#include "report/mesh_glb.h"

#include <cstring>

#include <tiny_gltf.h>

#include "core/error.h"
#include "io/exr.h"

namespace dvrx::report {

namespace fs = std::filesystem;

void writeMeshGlb(const TriangleMesh& mesh, const fs::path& path, const std::string& name) {
    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = "dvrx";
    tinygltf::Scene scene;
    scene.name = name;
    if (!mesh.indices.empty()) {
        // One buffer: positions, normals, indices, each 4-byte aligned.
        tinygltf::Buffer buffer;
        auto append = [&](const void* data, size_t bytes) {
            const size_t off = buffer.data.size();
            buffer.data.resize(off + bytes);
            std::memcpy(buffer.data.data() + off, data, bytes);
            return off;
        };
        const size_t nv = mesh.positions.size();
        const size_t posOff = append(mesh.positions.data(), nv * sizeof(glm::vec3));
        const size_t nrmOff = append(mesh.normals.data(), nv * sizeof(glm::vec3));
        const size_t idxOff = append(mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
        model.buffers.push_back(std::move(buffer));
        auto view = [&](size_t off, size_t bytes, int target) {
            tinygltf::BufferView v;
            v.buffer = 0;
            v.byteOffset = off;
            v.byteLength = bytes;
            v.target = target;
            model.bufferViews.push_back(v);
            return int(model.bufferViews.size() - 1);
        };
        const int posView = view(posOff, nv * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER);
        const int nrmView = view(nrmOff, nv * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER);
        const int idxView = view(idxOff, mesh.indices.size() * sizeof(uint32_t),
                                 TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
        glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
        for (const auto& p : mesh.positions) {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        auto accessor = [&](int v, size_t count, int type, int component) {
            tinygltf::Accessor a;
            a.bufferView = v;
            a.byteOffset = 0;
            a.count = count;
            a.type = type;
            a.componentType = component;
            model.accessors.push_back(a);
            return int(model.accessors.size() - 1);
        };
        const int posAcc = accessor(posView, nv, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT);
        model.accessors[size_t(posAcc)].minValues = {lo.x, lo.y, lo.z};
        model.accessors[size_t(posAcc)].maxValues = {hi.x, hi.y, hi.z};
        const int nrmAcc = accessor(nrmView, nv, TINYGLTF_TYPE_VEC3, TINYGLTF_COMPONENT_TYPE_FLOAT);
        const int idxAcc = accessor(idxView, mesh.indices.size(), TINYGLTF_TYPE_SCALAR,
                                    TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
        tinygltf::Primitive prim;
        prim.attributes["POSITION"] = posAcc;
        prim.attributes["NORMAL"] = nrmAcc;
        prim.indices = idxAcc;
        prim.mode = TINYGLTF_MODE_TRIANGLES;
        tinygltf::Mesh m;
        m.name = name;
        m.primitives.push_back(prim);
        model.meshes.push_back(m);
        tinygltf::Node node;
        node.mesh = 0;
        node.name = name;
        model.nodes.push_back(node);
        scene.nodes.push_back(0);
    }
    model.scenes.push_back(scene);
    model.defaultScene = 0;
    writeFileAtomically(path, [&](const fs::path& tmp) {
        tinygltf::TinyGLTF gltf;
        if (!gltf.WriteGltfSceneToFile(&model, tmp.string(), false, true, false, true))
            throw InputError("", "--iso", path.string(), "could not write the glTF file");
    });
}

} // namespace dvrx::report
