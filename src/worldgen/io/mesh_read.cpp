// Mesh input for `[[object]] shape = "mesh"`: PLY (ASCII and binary little-endian) and OBJ.
// No library in the stack reads meshes; these readers take the common subsets and reject the
// rest with a message naming the file.
#include <worldgen/io/mesh_io.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include <worldgen/core/error.h>

namespace wg::io {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void bad(const fs::path& p, const std::string& what) { throw InputError(fmt::format("{}: {}", p.string(), what)); }

void check_indices(const fs::path& p, const TriangleMesh& m) {
  for (uint32_t i : m.indices)
    if (i >= m.positions.size()) bad(p, fmt::format("face index {} out of range (the mesh has {} vertices)", i, m.positions.size()));
  if (m.indices.empty()) bad(p, "the mesh has no faces");
}

void fan(std::vector<uint32_t>& out, const std::vector<uint32_t>& poly) {
  for (size_t k = 2; k < poly.size(); ++k) out.insert(out.end(), {poly[0], poly[k - 1], poly[k]});
}

struct PlyProperty {
  std::string name, type, count_type;  // count_type non-empty for lists
};

size_t type_size(const fs::path& p, const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  bad(p, fmt::format("unknown PLY property type '{}'", t));
}

double read_binary(const char*& c, const std::string& t) {
  double v = 0;
  const auto get = [&](auto x) { std::memcpy(&x, c, sizeof x); c += sizeof x; return double(x); };
  if (t == "char" || t == "int8") v = get(int8_t{});
  else if (t == "uchar" || t == "uint8") v = get(uint8_t{});
  else if (t == "short" || t == "int16") v = get(int16_t{});
  else if (t == "ushort" || t == "uint16") v = get(uint16_t{});
  else if (t == "int" || t == "int32") v = get(int32_t{});
  else if (t == "uint" || t == "uint32") v = get(uint32_t{});
  else if (t == "float" || t == "float32") v = get(float{});
  else v = get(double{});
  return v;
}

TriangleMesh read_ply(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::string line, format;
  std::getline(in, line);
  if (line.rfind("ply", 0) != 0) bad(p, "not a PLY file");
  struct Element {
    std::string name;
    size_t count = 0;
    std::vector<PlyProperty> props;
  };
  std::vector<Element> elements;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") ls >> format;
    else if (word == "element") {
      Element e;
      ls >> e.name >> e.count;
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) bad(p, "property before any element");
      PlyProperty pr;
      ls >> pr.type;
      if (pr.type == "list") ls >> pr.count_type >> pr.type;
      ls >> pr.name;
      elements.back().props.push_back(pr);
    } else if (word == "end_header") break;
  }
  if (format != "ascii" && format != "binary_little_endian") bad(p, fmt::format("PLY format '{}' is not supported (ascii, binary_little_endian)", format));
  const bool binary = format == "binary_little_endian";
  std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const char* c = body.data();
  const char* end = body.data() + body.size();
  std::istringstream text(binary ? std::string() : body);
  TriangleMesh m;
  for (const Element& e : elements) {
    const bool vertex = e.name == "vertex", face = e.name == "face";
    int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1;
    for (size_t k = 0; k < e.props.size(); ++k) {
      const auto& n = e.props[k].name;
      if (n == "x") ix = int(k);
      else if (n == "y") iy = int(k);
      else if (n == "z") iz = int(k);
      else if (n == "nx") inx = int(k);
      else if (n == "ny") iny = int(k);
      else if (n == "nz") inz = int(k);
    }
    if (vertex && (ix < 0 || iy < 0 || iz < 0)) bad(p, "vertex element without x, y, z");
    const bool normals = vertex && inx >= 0 && iny >= 0 && inz >= 0;
    std::vector<double> vals;
    std::vector<uint32_t> poly;
    for (size_t r = 0; r < e.count; ++r) {
      vals.clear();
      poly.clear();
      for (const PlyProperty& pr : e.props) {
        if (!pr.count_type.empty()) {
          size_t n = 0;
          if (binary) {
            if (c + type_size(p, pr.count_type) > end) bad(p, fmt::format("truncated in element '{}' {}", e.name, r));
            n = size_t(read_binary(c, pr.count_type));
          } else if (!(text >> n)) bad(p, fmt::format("bad list in element '{}' {}", e.name, r));
          for (size_t k = 0; k < n; ++k) {
            double v = 0;
            if (binary) {
              if (c + type_size(p, pr.type) > end) bad(p, fmt::format("truncated in element '{}' {}", e.name, r));
              v = read_binary(c, pr.type);
            } else if (!(text >> v)) bad(p, fmt::format("bad value in element '{}' {}", e.name, r));
            if (face && (pr.name == "vertex_indices" || pr.name == "vertex_index")) poly.push_back(uint32_t(v));
          }
          vals.push_back(0.0);
        } else {
          double v = 0;
          if (binary) {
            if (c + type_size(p, pr.type) > end) bad(p, fmt::format("truncated in element '{}' {}", e.name, r));
            v = read_binary(c, pr.type);
          } else if (!(text >> v)) bad(p, fmt::format("bad value in element '{}' {}", e.name, r));
          vals.push_back(v);
        }
      }
      if (vertex) {
        m.positions.push_back(Vec3f(Vec3d(vals[size_t(ix)], vals[size_t(iy)], vals[size_t(iz)])));
        if (normals) m.normals.push_back(Vec3f(Vec3d(vals[size_t(inx)], vals[size_t(iny)], vals[size_t(inz)])));
      } else if (face) {
        fan(m.indices, poly);
      }
    }
  }
  check_indices(p, m);
  return m;
}

TriangleMesh read_obj(const fs::path& p) {
  std::ifstream in(p);
  TriangleMesh m;
  std::vector<Vec3f> vn;
  std::vector<int64_t> vn_of_vertex;
  std::string line;
  size_t lineno = 0;
  std::vector<uint32_t> poly;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "v") {
      Vec3f v;
      if (!(ls >> v.x >> v.y >> v.z)) bad(p, fmt::format("line {}: bad vertex", lineno));
      m.positions.push_back(v);
    } else if (word == "vn") {
      Vec3f v;
      if (!(ls >> v.x >> v.y >> v.z)) bad(p, fmt::format("line {}: bad normal", lineno));
      vn.push_back(v);
    } else if (word == "f") {
      poly.clear();
      std::string tok;
      while (ls >> tok) {
        const auto slash = tok.find('/');
        long long vi = 0;
        try {
          vi = std::stoll(tok.substr(0, slash));
        } catch (...) {
          bad(p, fmt::format("line {}: bad face index '{}'", lineno, tok));
        }
        if (vi < 0) vi += int64_t(m.positions.size()) + 1;
        if (vi < 1 || vi > int64_t(m.positions.size())) bad(p, fmt::format("line {}: vertex {} out of range", lineno, vi));
        poly.push_back(uint32_t(vi - 1));
        const auto last = tok.rfind('/');
        if (slash != std::string::npos && last != std::string::npos && last + 1 < tok.size()) {
          long long ni = std::stoll(tok.substr(last + 1));
          if (ni < 0) ni += int64_t(vn.size()) + 1;
          if (ni >= 1 && ni <= int64_t(vn.size())) {
            vn_of_vertex.resize(m.positions.size(), -1);
            vn_of_vertex[size_t(vi - 1)] = ni - 1;
          }
        }
      }
      if (poly.size() < 3) bad(p, fmt::format("line {}: a face needs three vertices", lineno));
      fan(m.indices, poly);
    }
  }
  if (!vn_of_vertex.empty()) {
    vn_of_vertex.resize(m.positions.size(), -1);
    m.normals.resize(m.positions.size());
    for (size_t i = 0; i < m.positions.size(); ++i)
      m.normals[i] = vn_of_vertex[i] >= 0 ? vn[size_t(vn_of_vertex[i])] : Vec3f(0, 1, 0);
  }
  check_indices(p, m);
  return m;
}

}  // namespace

TriangleMesh read_mesh(const fs::path& path) {
  if (!fs::exists(path)) bad(path, "no such file");
  const auto ext = path.extension().string();
  if (ext == ".ply") return read_ply(path);
  if (ext == ".obj") return read_obj(path);
  bad(path, "meshes are read from .ply or .obj files");
}

}  // namespace wg::io
