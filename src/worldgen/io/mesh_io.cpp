#include <worldgen/io/mesh_io.h>

#include <fstream>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/os.h>

#include <worldgen/core/atomic_file.h>
#include <worldgen/core/error.h>

namespace wg::io {

namespace fs = std::filesystem;

namespace {

void write_ply(const fs::path& tmp, const TriangleMesh& m) {
  std::ofstream out(tmp, std::ios::binary);
  const size_t nf = m.indices.size() / 3;
  out << "ply\nformat binary_little_endian 1.0\ncomment worldgen terrain mesh, metres, y up\n"
      << "element vertex " << m.positions.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property float nx\nproperty float ny\nproperty float nz\n"
      << "element face " << nf << "\nproperty list uchar uint vertex_indices\nend_header\n";
  static_assert(std::endian::native == std::endian::little, "PLY writer assumes a little-endian host");
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const float v[6] = {m.positions[i].x, m.positions[i].y, m.positions[i].z, m.normals[i].x, m.normals[i].y, m.normals[i].z};
    out.write(reinterpret_cast<const char*>(v), sizeof v);
  }
  for (size_t f = 0; f < nf; ++f) {
    const unsigned char three = 3;
    out.write(reinterpret_cast<const char*>(&three), 1);
    out.write(reinterpret_cast<const char*>(&m.indices[3 * f]), 3 * sizeof(uint32_t));
  }
  out.close();
  if (!out) throw std::runtime_error(fmt::format("cannot write {}", tmp.string()));
}

void write_obj(const fs::path& tmp, const TriangleMesh& m) {
  auto out = fmt::output_file(tmp.string());
  out.print("# worldgen terrain mesh, metres, y up\n");
  for (const auto& p : m.positions) out.print("v {} {} {}\n", p.x, p.y, p.z);
  for (const auto& n : m.normals) out.print("vn {} {} {}\n", n.x, n.y, n.z);
  for (size_t f = 0; f + 2 < m.indices.size(); f += 3) {
    const uint32_t a = m.indices[f] + 1, b = m.indices[f + 1] + 1, c = m.indices[f + 2] + 1;
    out.print("f {}//{} {}//{} {}//{}\n", a, a, b, b, c, c);
  }
  out.close();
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

void write_mesh(const fs::path& path, const TriangleMesh& mesh) {
  const auto ext = path.extension().string();
  if (ext != ".ply" && ext != ".obj") throw InputError(fmt::format("{}: meshes are written as .ply or .obj", path.string()));
  AtomicFile file(path);
  if (ext == ".ply") write_ply(file.temp_path(), mesh);
  else write_obj(file.temp_path(), mesh);
  file.commit();
}

}  // namespace wg::io
