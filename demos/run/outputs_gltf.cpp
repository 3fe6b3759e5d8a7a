#include "outputs_gltf.h"

#include <cstring>
#include <limits>

#include <tiny_gltf.h>

namespace cleave::run {

namespace {

// Appends raw bytes to buffer 0 (4-byte aligned, as glTF requires for float and uint32 data) and
// returns the new buffer view's index.
int addView(tinygltf::Model& model, const void* data, std::size_t bytes, int target) {
  std::vector<unsigned char>& buf = model.buffers[0].data;
  while (buf.size() % 4) buf.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = buf.size();
  view.byteLength = bytes;
  view.target = target;
  const auto* p = static_cast<const unsigned char*>(data);
  buf.insert(buf.end(), p, p + bytes);
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

int addAccessor(tinygltf::Model& model, int view, int componentType, int type, std::size_t count) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = componentType;
  a.type = type;
  a.count = count;
  model.accessors.push_back(a);
  return static_cast<int>(model.accessors.size()) - 1;
}

int addMaterial(tinygltf::Model& model, const char* name, std::vector<double> colour, double roughness) {
  tinygltf::Material m;
  m.name = name;
  m.pbrMetallicRoughness.baseColorFactor = std::move(colour);
  m.pbrMetallicRoughness.metallicFactor = 0;
  m.pbrMetallicRoughness.roughnessFactor = roughness;
  m.doubleSided = false;
  model.materials.push_back(m);
  return static_cast<int>(model.materials.size()) - 1;
}

}  // namespace

Result<void> writeGltfSurface(const std::string& path, const FrameSurface& s) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "cleave-run";
  model.buffers.emplace_back();

  std::vector<float> positions, normals;
  positions.reserve(3 * s.positions.size());
  normals.reserve(3 * s.normals.size());
  std::vector<double> lo(3, std::numeric_limits<double>::max()), hi(3, std::numeric_limits<double>::lowest());
  for (std::size_t i = 0; i < s.positions.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const float p = float(s.positions[i][k]);
      positions.push_back(p);
      normals.push_back(float(s.normals[i][k]));
      lo[k] = std::min(lo[k], double(p));  // min/max of POSITION are required by the specification
      hi[k] = std::max(hi[k], double(p));
    }
  if (s.positions.empty()) lo = hi = {0, 0, 0};
  const int posAcc = addAccessor(model, addView(model, positions.data(), positions.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, s.positions.size());
  model.accessors[posAcc].minValues = lo;
  model.accessors[posAcc].maxValues = hi;
  const int nrmAcc = addAccessor(model, addView(model, normals.data(), normals.size() * sizeof(float), TINYGLTF_TARGET_ARRAY_BUFFER),
                                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, s.normals.size());

  tinygltf::Mesh mesh;
  mesh.name = "cleave surface";
  const int exterior = addMaterial(model, "exterior", {0.72, 0.74, 0.78, 1}, 0.6);
  const int fracture = addMaterial(model, "fracture", {0.85, 0.25, 0.15, 1}, 0.9);
  for (SurfaceFaceKind kind : {SurfaceFaceKind::Exterior, SurfaceFaceKind::Fracture}) {
    std::vector<std::uint32_t> indices;
    for (std::size_t t = 0; t < s.triangles.size(); ++t)
      if (s.kind[t] == kind)
        for (int v : s.triangles[t]) indices.push_back(std::uint32_t(v));
    if (indices.empty()) continue;
    tinygltf::Primitive prim;
    prim.attributes["POSITION"] = posAcc;
    prim.attributes["NORMAL"] = nrmAcc;
    prim.indices = addAccessor(model, addView(model, indices.data(), indices.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                               TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, indices.size());
    prim.material = kind == SurfaceFaceKind::Exterior ? exterior : fracture;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    mesh.primitives.push_back(prim);
  }
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.mesh = 0;
  node.name = "cleave";
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes.push_back(0);
  model.scenes.push_back(scene);
  model.defaultScene = 0;

  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&model, path, true, true, false, true)) return Error{path + ": cannot write glTF"};
  return {};
}

}  // namespace cleave::run
