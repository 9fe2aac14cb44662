#include <worldgen/io/mesh_io.h>

#include <fstream>
#include <stdexcept>

#include <algorithm>
#include <cmath>
#include <cstring>

#include <fmt/format.h>
#include <fmt/os.h>
#include <tiny_gltf.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>

namespace wg::io {

namespace fs = std::filesystem;

namespace {

const char* up_name(UpAxis up) { return up == UpAxis::Z ? "z up" : "y up"; }

uint8_t to_byte(float c) { return uint8_t(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f)); }

void write_ply(const fs::path& tmp, const TriangleMesh& m, const MeshExport& ex) {
  std::ofstream out(tmp, std::ios::binary);
  const size_t nf = m.indices.size() / 3;
  const bool colors = !ex.colors.empty();
  out << "ply\nformat binary_little_endian 1.0\ncomment worldgen terrain mesh, metres, " << up_name(ex.up) << "\n"
      << "element vertex " << m.positions.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property float nx\nproperty float ny\nproperty float nz\n"
      << (colors ? "property uchar red\nproperty uchar green\nproperty uchar blue\n" : "")
      << "element face " << nf << "\nproperty list uchar uint vertex_indices\nend_header\n";
  static_assert(std::endian::native == std::endian::little, "PLY writer assumes a little-endian host");
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const float v[6] = {m.positions[i].x, m.positions[i].y, m.positions[i].z, m.normals[i].x, m.normals[i].y, m.normals[i].z};
    out.write(reinterpret_cast<const char*>(v), sizeof v);
    if (colors) {
      const uint8_t c[3] = {to_byte(ex.colors[i].x), to_byte(ex.colors[i].y), to_byte(ex.colors[i].z)};
      out.write(reinterpret_cast<const char*>(c), sizeof c);
    }
  }
  for (size_t f = 0; f < nf; ++f) {
    const unsigned char three = 3;
    out.write(reinterpret_cast<const char*>(&three), 1);
    out.write(reinterpret_cast<const char*>(&m.indices[3 * f]), 3 * sizeof(uint32_t));
  }
  out.close();
  if (!out) throw std::runtime_error(fmt::format("cannot write {}", tmp.string()));
}

void write_obj(const fs::path& tmp, const TriangleMesh& m, const MeshExport& ex) {
  auto out = fmt::output_file(tmp.string());
  out.print("# worldgen terrain mesh, metres, {}\n", up_name(ex.up));
  for (const auto& p : m.positions) out.print("v {} {} {}\n", p.x, p.y, p.z);
  for (const auto& n : m.normals) out.print("vn {} {} {}\n", n.x, n.y, n.z);
  for (size_t f = 0; f + 2 < m.indices.size(); f += 3) {
    const uint32_t a = m.indices[f] + 1, b = m.indices[f + 1] + 1, c = m.indices[f + 2] + 1;
    out.print("f {}//{} {}//{} {}//{}\n", a, a, b, b, c, c);
  }
  out.close();
}

// glTF 2.0 binary: one buffer (positions, normals, colours, indices), one mesh, one node;
// y up and metres, as the specification says
void write_glb(const fs::path& tmp, const TriangleMesh& m, const MeshExport& ex) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "worldgen";
  tinygltf::Buffer buffer;
  const auto append = [&](const void* data, size_t bytes) {
    const size_t at = buffer.data.size();
    buffer.data.resize(at + bytes);
    std::memcpy(buffer.data.data() + at, data, bytes);
    buffer.data.resize((buffer.data.size() + 3) & ~size_t(3));  // 4-byte alignment
    return at;
  };
  const auto view = [&](size_t offset, size_t bytes, int target) {
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = offset;
    v.byteLength = bytes;
    v.target = target;
    model.bufferViews.push_back(v);
    return int(model.bufferViews.size() - 1);
  };
  const auto accessor = [&](int view_index, int component, int type, size_t count) {
    tinygltf::Accessor a;
    a.bufferView = view_index;
    a.componentType = component;
    a.type = type;
    a.count = count;
    model.accessors.push_back(a);
    return int(model.accessors.size() - 1);
  };
  const size_t n = m.positions.size(), v3 = n * 3 * sizeof(float);
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  const int pos = accessor(view(append(m.positions.data(), v3), v3, TINYGLTF_TARGET_ARRAY_BUFFER), TINYGLTF_COMPONENT_TYPE_FLOAT,
                           TINYGLTF_TYPE_VEC3, n);
  Vec3f lo(1e30f), hi(-1e30f);
  for (const auto& p : m.positions) lo = min(lo, p), hi = max(hi, p);
  model.accessors[size_t(pos)].minValues = {lo.x, lo.y, lo.z};
  model.accessors[size_t(pos)].maxValues = {hi.x, hi.y, hi.z};
  prim.attributes["POSITION"] = pos;
  if (m.normals.size() == n)
    prim.attributes["NORMAL"] = accessor(view(append(m.normals.data(), v3), v3, TINYGLTF_TARGET_ARRAY_BUFFER),
                                         TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n);
  if (ex.colors.size() == n)
    prim.attributes["COLOR_0"] = accessor(view(append(ex.colors.data(), v3), v3, TINYGLTF_TARGET_ARRAY_BUFFER),
                                          TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n);
  const size_t ib = m.indices.size() * sizeof(uint32_t);
  prim.indices = accessor(view(append(m.indices.data(), ib), ib, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER), TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                          TINYGLTF_TYPE_SCALAR, m.indices.size());
  // the surface colours ride on the vertices; the material is plain and rough
  tinygltf::Material mat;
  mat.name = ex.name;
  mat.pbrMetallicRoughness.baseColorFactor = {1.0, 1.0, 1.0, 1.0};
  mat.pbrMetallicRoughness.metallicFactor = 0.0;
  mat.pbrMetallicRoughness.roughnessFactor = 1.0;
  mat.doubleSided = false;
  model.materials.push_back(mat);
  prim.material = 0;
  tinygltf::Mesh mesh;
  mesh.name = ex.name;
  mesh.primitives.push_back(prim);
  model.meshes.push_back(mesh);
  tinygltf::Node node;
  node.name = ex.name;
  node.mesh = 0;
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  model.buffers.push_back(std::move(buffer));
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&model, tmp.string(), true, true, false, true))
    throw std::runtime_error(fmt::format("cannot write {}", tmp.string()));
}

}  // namespace

void write_points_ply(const fs::path& path, const PointCloud& p) {
  const size_t n = p.positions.size() / 3, np = p.property_names.size();
  if (p.positions.size() != 3 * n || p.properties.size() != n * np)
    throw std::invalid_argument("write_points_ply: property count does not match the points");
  AtomicFile file(path);
  {
    std::ofstream out(file.temp_path(), std::ios::binary);
    out << "ply\nformat binary_little_endian 1.0\n";
    if (!p.comment.empty()) out << "comment " << p.comment << "\n";
    out << "element vertex " << n << "\nproperty float x\nproperty float y\nproperty float z\n";
    for (const auto& name : p.property_names) out << "property float " << name << "\n";
    out << "end_header\n";
    for (size_t i = 0; i < n; ++i) {
      out.write(reinterpret_cast<const char*>(&p.positions[3 * i]), 3 * sizeof(float));
      if (np) out.write(reinterpret_cast<const char*>(&p.properties[np * i]), std::streamsize(np * sizeof(float)));
    }
    out.close();
    if (!out) throw std::runtime_error(fmt::format("cannot write {}", file.temp_path().string()));
  }
  file.commit();
}

void write_mesh(const fs::path& path, const TriangleMesh& mesh, const MeshExport& ex) {
  const auto ext = path.extension().string();
  if (ext != ".ply" && ext != ".obj" && ext != ".glb")
    throw InputError(fmt::format("{}: meshes are written as .ply, .obj or .glb", path.string()));
  if (!ex.colors.empty() && ex.colors.size() != mesh.positions.size())
    throw std::invalid_argument("write_mesh: one colour per vertex");
  AtomicFile file(path);
  if (ext == ".glb") {
    write_glb(file.temp_path(), mesh, ex);
  } else {
    TriangleMesh m = mesh;
    for (auto& p : m.positions) p = to_file_frame(p, ex.up);
    for (auto& n : m.normals) n = to_file_frame(n, ex.up);
    if (ext == ".ply") write_ply(file.temp_path(), m, ex);
    else write_obj(file.temp_path(), m, ex);
  }
  file.commit();
}

}  // namespace wg::io
